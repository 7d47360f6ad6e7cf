"""Hostile and careless callers of the Python module (issue 35, "The Python module"): each test
replays one reported case. Cases that used to kill the interpreter (SIGSEGV, an aborted
allocation) run in a child process, so that a regression fails this test instead of the run."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import brume
from conftest import REPO

VDB = REPO / "scenes" / "data" / "smoke_plume.vdb"


def run_child(code: str, *, address_space: int | None = None) -> subprocess.CompletedProcess:
    """Runs `code` in a fresh interpreter (optionally under an address-space limit, as
    `ulimit -v` sets); its last stdout line is what it reports."""
    prelude = "import resource, sys\n"
    if address_space is not None and not sys.platform.startswith("linux"):
        pytest.skip("the address-space limit (ulimit -v) is a Linux test")
    if address_space is not None:
        prelude += (
            f"resource.setrlimit(resource.RLIMIT_AS, ({address_space}, resource.RLIM_INFINITY))\n"
        )
    env = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    return subprocess.run(
        [sys.executable, "-c", prelude + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        check=False,
    )


def reported(r: subprocess.CompletedProcess) -> str:
    assert r.returncode == 0, f"the child died (rc {r.returncode}): {r.stderr[-2000:]}"
    return r.stdout.strip().splitlines()[-1]


SMALL_SCENE = {
    "film": {"resolution": [4, 4]},
    "camera": {"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0]},
    "integrator": {"type": "path"},
    "medium": [
        {
            "type": "homogeneous",
            "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1},
            "sigma_a": 0.5,
            "sigma_s": 0.5,
        }
    ],
    "light": [{"type": "environment", "radiance": 1.0}],
}


# --- load_dict recursion -------------------------------------------------------------------


@pytest.mark.parametrize(
    "build",
    [
        'd = {"camera": {"type": "perspective"}}\nd["self"] = d',
        'l = [0.0, 1.0]\nl.append(l)\nd = {"camera": {"type": "perspective", "position": l}}',
        "p = 0.0\nfor _ in range(20000):\n    p = [p]\n"
        'd = {"camera": {"type": "perspective", "position": p}}',
    ],
    ids=["self-containing dict", "self-containing list", "20000 nested lists"],
)
def test_load_dict_refuses_cycles_and_deep_nesting(build: str) -> None:
    r = run_child(
        build
        + """
import brume
try:
    brume.load_dict(d)
    print("loaded")
except brume.SceneError as e:
    print("SceneError", e.key, "|", e)
"""
    )
    out = reported(r)
    assert out.startswith("SceneError"), out
    assert "contains itself" in out or "nested" in out, out


# --- memory budgets ------------------------------------------------------------------------

GIB = 1 << 30


def test_from_numpy_has_a_memory_budget() -> None:
    # A zero-stride view: 4 bytes of data, 30 million samples, 3.75 million sparse 8³ bricks.
    a = np.broadcast_to(np.float32(1.0), (1, 1, 30_000_000))
    with pytest.raises(brume.MemoryBudgetError) as e:
        brume.from_numpy(a, max_memory=64 << 20)
    assert isinstance(e.value, MemoryError) and isinstance(e.value, brume.BrumeError)
    # Under `ulimit -v 4G` the default budget (the process's limit) refuses it instead of the
    # allocation aborting the process; load_dict does the same check with the same error.
    r = run_child(
        """
import numpy as np, brume
a = np.broadcast_to(np.float32(1.0), (1, 1, 30_000_000))
out = []
try:
    brume.from_numpy(a)
    out.append("built")
except MemoryError as e:
    out.append(type(e).__name__)
try:
    brume.load_dict({
        "camera": {"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0]},
        "grids": {"d": {"type": "array", "data": a}},
        "medium": [{"type": "grid", "density": "d", "sigma_s": 1.0}],
    })
    out.append("loaded")
except MemoryError as e:
    out.append(type(e).__name__)
print(*out)
""",
        address_space=4 * GIB,
    )
    assert reported(r) == "MemoryBudgetError MemoryBudgetError"


def test_load_dict_refuses_a_large_array_before_copying_it() -> None:
    r = run_child(
        """
import resource
import numpy as np, brume
a = np.broadcast_to(np.float32(1.0), (1, 1, 10**8))   # declares 400 MB, holds 4 bytes
scene = {
    "camera": {"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0]},
    "grids": {"d": {"type": "array", "data": a}},
    "medium": [{"type": "grid", "density": "d", "sigma_s": 1.0}],
}
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
try:
    brume.load_dict(scene, max_memory=1_000_000)
    what = "loaded"
except brume.MemoryBudgetError as e:
    what = f"refused:{e.key}"
grown = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
print(what, grown * (1 if sys.platform == "darwin" else 1024))   # KiB, except on macOS
"""
    )
    what, grown = reported(r).split()
    assert what == "refused:grids.d.data", what
    assert int(grown) < 200e6, f"peak RSS grew by {int(grown) / 2**20:.0f} MiB"


def test_memory_budget_errors_have_one_type(tmp_path: Path) -> None:
    # A raw file, a VDB file and an in-memory array over the budget: the same exception type,
    # from load_file and load_dict alike.
    raw = tmp_path / "cube.raw"
    np.ones((32, 32, 32), dtype=np.float32).tofile(raw)
    grids = {
        "raw": {"type": "raw", "file": str(raw), "dims": [32, 32, 32], "kind": "f32"},
        "vdb": {"type": "vdb", "file": str(VDB), "grid": "density"},
        "array": {"type": "array", "data": np.random.default_rng(1).random((32, 32, 32))},
    }
    for name, src in grids.items():
        toml_src = "\n".join(
            f"{k} = {v!r}".replace("'", '"') for k, v in src.items() if k != "data"
        )
        if name != "array":
            scene = tmp_path / f"{name}.toml"
            scene.write_text(
                '[camera]\ntype = "perspective"\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n'
                f"[grids.g]\n{toml_src}\n"
                '[[medium]]\ntype = "grid"\ndensity = "g"\nsigma_s = 1.0\n'
            )
            with pytest.raises(brume.MemoryBudgetError, match="memory budget") as e:
                brume.load_file(scene, max_memory=10_000)
            assert isinstance(e.value, MemoryError), name
        d = {
            "camera": {"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0]},
            "grids": {"g": src},
            "medium": [{"type": "grid", "density": "g", "sigma_s": 1.0}],
        }
        with pytest.raises(brume.MemoryBudgetError, match="memory budget") as e:
            brume.load_dict(d, max_memory=10_000)
        # The key of the source, or (the VDB reader's own budget) the VDB file.
        assert e.value.key.startswith("grids.g") or e.value.file == str(VDB), (name, e.value.key)
    # The film too, and the scene's own render.max_memory.
    d = dict(SMALL_SCENE, film={"resolution": [4000, 4000]}, render={"max_memory": "1M"})
    with pytest.raises(brume.MemoryBudgetError) as e:
        brume.load_dict(d)
    assert e.value.key == "film.resolution"


# --- probe ---------------------------------------------------------------------------------


def volumes() -> list:
    a = np.arange(27, dtype=np.float32).reshape(3, 3, 3) + 1
    return [brume.from_numpy(a), brume.vdb.open(VDB)["density"]]


@pytest.mark.parametrize("v", volumes(), ids=["from_numpy", "vdb"])
def test_probe_refuses_out_of_range_and_non_integer_indices(v) -> None:
    good = v.probe([1, 1, 1])
    assert v.probe(np.array([1.0, 1.0, 1.0])) == good  # integral floats are integers
    assert v.probe(np.array([1, 1, 1], dtype=np.uint64)) == good
    for bad in ([2**32 + 1, 1, 1], [-(2**31) - 1, 0, 0], [2**70, 0, 0], np.array([2**40, 0, 0])):
        with pytest.raises(ValueError, match="int32"):
            v.probe(bad)
    for bad in ([10.9, 0, 0], [np.nan, 0, 0], [np.inf, 0, 0], [[0, 0, 0], [0.5, 0, 0]]):
        with pytest.raises(ValueError):
            v.probe(bad)
    for bad in ([1j, 0, 0], ["1", "1", "1"], [True, False, True]):
        with pytest.raises(TypeError):
            v.probe(bad)
    # The extremes of the range are valid indices (the background there).
    v.probe([[2**31 - 1, 2**31 - 1, 2**31 - 1], [-(2**31)] * 3])


# --- complex arrays ------------------------------------------------------------------------


def test_complex_arrays_are_refused() -> None:
    c = np.ones((4, 4, 4), dtype=np.complex64) * (1 + 2j)
    with pytest.raises(TypeError, match="complex"):
        brume.from_numpy(c)
    d = {
        "camera": {"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0]},
        "grids": {"g": {"type": "array", "data": c}},
        "medium": [{"type": "grid", "density": "g", "sigma_s": 1.0}],
    }
    with pytest.raises(brume.SceneError, match="complex") as e:
        brume.load_dict(d)
    assert e.value.key == "grids.g.data"
    for bad in (np.array([[["a"]]]), np.zeros((2, 2, 2), dtype="datetime64[s]")):
        with pytest.raises(TypeError):
            brume.from_numpy(bad)


# --- sample at NaN -------------------------------------------------------------------------


@pytest.mark.parametrize("v", volumes(), ids=["from_numpy", "vdb"])
def test_sample_at_a_nan_coordinate_is_nan(v) -> None:
    out = v.sample([[np.nan, 0, 0], [0, np.inf, 0], [1, 1, 1]])
    assert np.isnan(out[0]) and np.isnan(out[1]) and np.isfinite(out[2])
    assert np.isnan(v.sample([0.5, 0.5, np.nan]))


# --- friction ------------------------------------------------------------------------------


def readme_dict_example() -> str:
    """The `load_dict` example of the README's "From Python" section, as code."""
    text = (REPO / "README.md").read_text()
    section = text.split("## From Python", 1)[1].split("\n## ", 1)[0]
    code = section.split("```python", 1)[1].split("```", 1)[0]
    # From the paragraph that builds the dict scene to the dict's end.
    lines = code.splitlines()
    start = next(n for n, line in enumerate(lines) if line.startswith("scene = brume.load_dict("))
    while start > 0 and lines[start - 1].strip():
        start -= 1
    end = next(n for n in range(start, len(lines)) if lines[n].startswith("})"))
    return "\n".join(lines[start : end + 1])


def test_the_readme_load_dict_example_shows_something() -> None:
    ns: dict = {"brume": brume, "np": np}
    exec(readme_dict_example(), ns)
    r = brume.render(ns["scene"], spp=8, seed=1, threads=2, resolution=(24, 24))
    y = r.rgb.mean(axis=-1)
    se = r.stderr.mean(axis=-1)
    # A flat image (every pixel the same within noise) shows nothing: the centre must differ
    # from the corners by many standard errors.
    centre, corner = y[8:16, 8:16], y[:4, :4]
    diff = abs(centre.mean() - corner.mean())
    sigma = np.hypot(np.sqrt((se[8:16, 8:16] ** 2).mean() / 64), np.sqrt((se[:4, :4] ** 2).mean() / 16))
    assert diff > 5 * sigma and diff > 0.05 * max(centre.mean(), corner.mean()), (diff, sigma)


def test_render_takes_a_resolution() -> None:
    scene = brume.load_dict(SMALL_SCENE)
    r = brume.render(scene, spp=2, seed=3, threads=1, resolution=(8, 6))
    assert r.rgb.shape == (6, 8, 3)
    same = brume.render(
        brume.load_dict(dict(SMALL_SCENE, film={"resolution": [8, 6]})), spp=2, seed=3, threads=1
    )
    assert np.array_equal(r.rgb, same.rgb)
    assert scene.resolution == (4, 4)  # the scene itself is unchanged
    for bad in ((0, 4), (4, 70000), (4,), "8x6"):
        with pytest.raises((ValueError, TypeError)):
            brume.render(scene, spp=1, resolution=bad)


def test_aovs_as_a_string() -> None:
    scene = brume.load_dict(SMALL_SCENE)
    r = brume.render(scene, spp=1, aovs="depth")
    assert list(r.aovs) == ["depth"]
    r = brume.render(scene, spp=1, aovs="depth, albedo")
    assert sorted(r.aovs) == ["albedo", "depth"]
    with pytest.raises(ValueError, match="`dpth`"):
        brume.render(scene, spp=1, aovs="dpth")


def test_nan_in_a_dict_array_is_a_scene_error_naming_the_key() -> None:
    a = np.ones((4, 4, 4), dtype=np.float32)
    a[1, 2, 3] = np.nan
    d = {
        "camera": {"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0]},
        "grids": {"density": {"type": "array", "data": a}},
        "medium": [{"type": "grid", "density": "density", "sigma_s": 1.0}],
    }
    with pytest.raises(brume.SceneError) as e:
        brume.load_dict(d)
    assert e.value.key.startswith("grids.density"), e.value.key
    assert "dict.toml" not in str(e.value) and e.value.file is None, str(e.value)
    assert "[1, 2, 3]" in str(e.value)
    assert "sanitize=True" in str(e.value) and "--sanitize" not in str(e.value)


def test_the_readme_says_how_to_see_the_build() -> None:
    text = (REPO / "README.md").read_text()
    section = text.split("## From Python", 1)[1].split("\n## ", 1)[0]
    assert "pip install -v ./python" in section
