"""Notebook-style example: load an OpenVDB file, render it at two sample counts, and plot the
image error against render time.

    pip install ./python matplotlib
    python examples/python/vdb_error_vs_time.py [FILE.vdb] [--grid density] [-o error_vs_time.png]

Each cell below is a step you would run in Jupyter. The error of each render is measured two
ways: against a reference render with many more samples (the "true" relative RMSE), and by
brume's own estimate from the per-pixel standard errors (``result.rel_rmse``), which needs no
reference. Monte Carlo error falls as 1/sqrt(time), so both lie near a line of slope -1/2 on the
log-log plot.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import brume

HERE = Path(__file__).resolve().parent
DEFAULT_VDB = HERE.parents[1] / "scenes" / "data" / "smoke_plume.vdb"

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("vdb", nargs="?", default=str(DEFAULT_VDB))
parser.add_argument("--grid", default=None, help="grid name (default: the first scalar grid)")
parser.add_argument("--spp", type=int, nargs=2, default=[4, 32], help="the two sample counts")
parser.add_argument("--reference-spp", type=int, default=512)
parser.add_argument("--resolution", type=int, nargs=2, default=[160, 200])
parser.add_argument("-o", "--output", default="error_vs_time.png")
args = parser.parse_args()

# %% 1. Open the file with brume's own reader and look at its grids.
f = brume.vdb.open(args.vdb)
for g in f.grid_info():
    print(f"{g['name']:>12}: {g['value_type']}, {g['active_voxels']} active voxels, bbox {g['index_bbox']}")
name = args.grid or next(n for n in f.grids if f[n].components == 1 and f[n].index_bbox is not None)
grid = f[name]
values, index_to_world = grid.to_numpy()
print(f"grid {name!r}: dense {values.shape}, values in [{values.min():.3g}, {values.max():.3g}]")

# %% 2. Frame the grid: its world-space bounding box from the dense block's corners.
corners = np.array([[i, j, k, 1.0] for i in (0, values.shape[0]) for j in (0, values.shape[1]) for k in (0, values.shape[2])])
world = (index_to_world @ corners.T).T[:, :3]
lo, hi = world.min(axis=0), world.max(axis=0)
center, size = (lo + hi) / 2, float(np.linalg.norm(hi - lo))

# %% 3. The scene as a dict (the structure of a TOML scene file).
scene = brume.load_dict(
    {
        "name": "vdb_example",
        "film": {"resolution": list(args.resolution)},
        "camera": {
            "type": "perspective",
            "position": (center + np.array([0.1, 0.15, 1.0]) * 1.6 * size).tolist(),
            "look_at": center.tolist(),
            "fov": 36,
        },
        "integrator": {"type": "path"},
        "grids": {"density": {"type": "vdb", "file": str(Path(args.vdb).resolve()), "grid": name}},
        "medium": [
            {"type": "grid", "density": "density", "sigma_s": 9.0, "sigma_a": 1.0, "phase": {"type": "hg", "g": 0.3}}
        ],
        "light": [
            {"type": "directional", "direction": [-0.7, -0.5, -0.5], "irradiance": [4.0, 3.3, 2.6]},
            {"type": "environment", "radiance": [0.10, 0.13, 0.2]},
        ],
    }
)
print(scene)

# %% 4. A reference, then the two sample counts, with a progress readout.
def progress(done: int, total: int) -> None:
    print(f"\r  {done}/{total} spp", end="", flush=True)

print(f"reference at {args.reference_spp} spp")
reference = brume.render(scene, spp=args.reference_spp, seed=1000, progress=progress)
print(f"\n  {reference}")
ref = reference.rgb.astype(np.float64)


def rel_rmse(rgb: np.ndarray) -> float:
    """Per-pixel relative RMSE against the reference, as brume defines its estimate:
    sqrt(mean over pixels of |rgb - ref|² / (|ref|² + 1e-4)). It includes the reference's own
    noise (its estimate is printed above), so keep reference_spp well above the sample counts."""
    d2 = np.sum((rgb - ref) ** 2, axis=-1)
    return float(np.sqrt(np.mean(d2 / (np.sum(ref**2, axis=-1) + 1e-4))))


rows = []
for spp in args.spp:
    r = brume.render(scene, spp=spp, seed=1)
    true_err = rel_rmse(r.rgb)
    rows.append((spp, r.seconds, true_err, r.rel_rmse))
    print(f"{spp:>5} spp: {r.seconds:.2f} s, rel. RMSE {true_err:.4f} (vs reference), {r.rel_rmse:.4f} (brume's estimate)")
    r.write_png(f"vdb_example_{spp}spp.png")

# %% 5. Plot error against time.
import matplotlib  # noqa: E402

matplotlib.use("Agg")  # a file, not a window; drop this line in a notebook
import matplotlib.pyplot as plt  # noqa: E402

spp, secs, true_err, est = (np.array(c) for c in zip(*rows))
fig, ax = plt.subplots(figsize=(5, 3.6))
ax.loglog(secs, true_err, "o-", label="vs reference")
ax.loglog(secs, est, "s--", label="brume's estimate (rel_rmse)")
t = np.geomspace(secs.min(), secs.max(), 20)
ax.loglog(t, true_err[0] * np.sqrt(secs[0] / t), ":", color="grey", label=r"$\propto 1/\sqrt{t}$")
for s, x, y in zip(spp, secs, true_err):
    ax.annotate(f"{s} spp", (x, y), textcoords="offset points", xytext=(6, 4))
ax.set_xlabel("render time [s]")
ax.set_ylabel("relative RMSE")
ax.set_title(f"{Path(args.vdb).name}: error vs time")
ax.legend()
fig.tight_layout()
fig.savefig(args.output, dpi=120)
print(f"wrote {args.output}")
