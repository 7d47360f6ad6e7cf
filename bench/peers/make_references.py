#!/usr/bin/env python3
"""Make the Mitsuba 3 reference images that tests/peer_mitsuba.rs compares brume against.

Run from the repository root:  python3 bench/peers/make_references.py [--spp N] [--seeds K]

1. `cargo test --release --test peer_mitsuba -- --ignored write_reference_jobs` writes, for each
   twin scene (scenes/bench/mitsuba_*.toml) at 32x24 pixels, NAME.job.json (and NAME.vol for a
   grid) into tests/data/mitsuba/ (skip with --no-cargo to reuse the committed ones);
2. each job is rendered by mitsuba_render.py with K independent seeds of N spp;
3. NAME_ref.exr holds the mean of the K images, NAME_se.exr the standard error of that mean per
   pixel and channel (sample standard deviation over the seeds / sqrt(K)), NAME_ref.json the
   settings (spp per seed, seeds, Mitsuba version, render seconds).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
DATA = os.path.join(ROOT, "tests", "data", "mitsuba")
NAMES = ["mitsuba_cube", "mitsuba_grid"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=16384, help="samples per pixel per seed")
    ap.add_argument("--seeds", type=int, default=4, help="independent renders (>= 2)")
    ap.add_argument("--threads", type=int, default=0, help="0 = all cores")
    ap.add_argument("--no-cargo", action="store_true", help="reuse the committed job files")
    args = ap.parse_args()
    if args.seeds < 2:
        sys.exit("--seeds must be at least 2 (the standard error needs a spread)")
    if not args.no_cargo:
        subprocess.run(
            ["cargo", "test", "--release", "--test", "peer_mitsuba", "--",
             "--ignored", "write_reference_jobs"],
            cwd=ROOT, check=True)

    import numpy as np
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    for name in NAMES:
        with open(os.path.join(DATA, f"{name}.job.json"), encoding="utf-8") as f:
            job = json.load(f)
        if "vol" in job["medium"]:
            job["medium"]["vol"] = os.path.join(DATA, job["medium"]["vol"])
        images, seconds, version = [], 0.0, ""
        with tempfile.TemporaryDirectory() as tmp:
            for k in range(args.seeds):
                out = os.path.join(tmp, f"{name}_{k}.exr")
                j = dict(job, spp=args.spp, seed=1000 + k, threads=args.threads or None,
                         output=out)
                path = os.path.join(tmp, f"{name}_{k}.json")
                with open(path, "w", encoding="utf-8") as f:
                    json.dump(j, f)
                r = subprocess.run(
                    [sys.executable, os.path.join(HERE, "mitsuba_render.py"), path],
                    check=True, capture_output=True, text=True)
                info = json.loads(r.stdout.strip().splitlines()[-1])
                seconds += info["render_seconds"]
                version = info["mitsuba"]
                images.append(np.array(mi.Bitmap(out), dtype=np.float64)[..., :3])
        stack = np.stack(images)
        mean = stack.mean(axis=0)
        se = stack.std(axis=0, ddof=1) / np.sqrt(args.seeds)
        for suffix, img in (("ref", mean), ("se", se)):
            mi.Bitmap(img.astype(np.float32), pixel_format=mi.Bitmap.PixelFormat.RGB).write(
                os.path.join(DATA, f"{name}_{suffix}.exr"))
        with open(os.path.join(DATA, f"{name}_ref.json"), "w", encoding="utf-8") as f:
            json.dump({"spp_per_seed": args.spp, "seeds": args.seeds, "mitsuba": version,
                       "variant": "scalar_rgb", "render_seconds": seconds}, f, indent=2)
            f.write("\n")
        print(f"{name}: {args.seeds} x {args.spp} spp in {seconds:.1f} s, "
              f"mean {mean.mean(axis=(0, 1))}, mean se {se.mean():.2e}")


if __name__ == "__main__":
    main()
