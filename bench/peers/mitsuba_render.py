#!/usr/bin/env python3
"""Render one brume twin scene with Mitsuba 3 (scalar_rgb) and report the time spent.

Usage: mitsuba_render.py JOB.json   (or the job's JSON text as the argument, or on stdin)

The job is written by brume (`brume::bench::peer::MitsubaJob`); its keys:

  resolution  [w, h]                 pixels
  spp         int                    samples per pixel (independent sampler)
  seed        int                    sampler seed
  threads     int or null            worker threads (drjit's thread pool; null = all cores)
  output      path                   EXR written here (linear RGB float32)
  max_depth   int                    Mitsuba's volpath max_depth (brume's max_depth + 1)
  rr_depth    int                    Mitsuba's volpath rr_depth
  camera      {position, look_at, up, fov_y}   perspective pinhole, fov in degrees, vertical
  medium      {type: "homogeneous", to_world, sigma_t: rgb, albedo: rgb, g}
           or {type: "grid", to_world, vol: path, scale: float, albedo: rgb, g}
              to_world: 4x4 row-major matrix taking Mitsuba's cube [-1, 1]^3 to world space;
              the grid volume fills the same box (its unit cube mapped by to_world·T(-1)·S(2)).
  lights      list of {type: "directional", direction, irradiance}
                      or {type: "constant", radiance}

Relative paths (output, vol) are relative to the job file's folder (or the current folder when
the job comes as text). Prints one JSON line: {"load_seconds", "render_seconds", "spp",
"threads", "mitsuba"}; render_seconds covers mi.render only (no import, no scene load, no write).
"""

import json
import os
import sys
import time


def load_job(argv):
    if len(argv) > 1 and os.path.isfile(argv[1]):
        with open(argv[1], encoding="utf-8") as f:
            return json.load(f), os.path.dirname(os.path.abspath(argv[1]))
    text = argv[1] if len(argv) > 1 else sys.stdin.read()
    return json.loads(text), os.getcwd()


def rgb(v):
    return {"type": "rgb", "value": [float(x) for x in v]}


def scene_dict(mi, job, base):
    T = mi.ScalarTransform4f
    cam = job["camera"]
    w, h = job["resolution"]
    scene = {
        "type": "scene",
        "integrator": {
            "type": "volpath",
            "max_depth": int(job["max_depth"]),
            "rr_depth": int(job["rr_depth"]),
        },
        "sensor": {
            "type": "perspective",
            "fov": float(cam["fov_y"]),
            "fov_axis": "y",
            "to_world": T().look_at(origin=cam["position"], target=cam["look_at"], up=cam["up"]),
            "sampler": {"type": "independent", "sample_count": int(job["spp"]), "seed": int(job["seed"])},
            "film": {
                "type": "hdrfilm",
                "width": int(w),
                "height": int(h),
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
                "component_format": "float32",
            },
        },
    }
    med = job["medium"]
    to_world = T(med["to_world"])
    phase = {"type": "hg", "g": float(med.get("g", 0.0))}
    if med["type"] == "homogeneous":
        # Mitsuba's RGB constants must lie in [0, 1]: the peak goes into `scale`.
        peak = max(float(x) for x in med["sigma_t"])
        if peak <= 0.0:
            raise ValueError("medium.sigma_t must have a positive channel")
        medium = {
            "type": "homogeneous",
            "sigma_t": rgb([float(x) / peak for x in med["sigma_t"]]),
            "albedo": rgb(med["albedo"]),
            "scale": peak,
            "phase": phase,
        }
    elif med["type"] == "grid":
        vol = os.path.join(base, med["vol"])
        grid_to_world = to_world @ T().translate([-1.0, -1.0, -1.0]) @ T().scale(2.0)
        medium = {
            "type": "heterogeneous",
            "sigma_t": {
                "type": "gridvolume",
                "filename": vol,
                "filter_type": "trilinear",
                "to_world": grid_to_world,
            },
            "albedo": rgb(med["albedo"]),
            "scale": float(med["scale"]),
            "phase": phase,
        }
    else:
        raise ValueError(f"medium type {med['type']!r}: expected 'homogeneous' or 'grid'")
    scene["box"] = {
        "type": "cube",
        "to_world": to_world,
        "bsdf": {"type": "null"},
        "interior": medium,
    }
    for i, light in enumerate(job["lights"]):
        if light["type"] == "directional":
            scene[f"light{i}"] = {
                "type": "directional",
                "direction": [float(x) for x in light["direction"]],
                "irradiance": rgb(light["irradiance"]),
            }
        elif light["type"] == "constant":
            scene[f"light{i}"] = {"type": "constant", "radiance": rgb(light["radiance"])}
        else:
            raise ValueError(f"light type {light['type']!r}: expected 'directional' or 'constant'")
    return scene


def main(argv):
    job, base = load_job(argv)
    import drjit as dr

    # Before Mitsuba starts its pool: N threads = the calling thread + N - 1 workers.
    if job.get("threads"):
        dr.set_thread_count(int(job["threads"]))
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    mi.set_log_level(mi.LogLevel.Warn)
    t0 = time.perf_counter()
    scene = mi.load_dict(scene_dict(mi, job, base))
    t1 = time.perf_counter()
    img = mi.render(scene, spp=int(job["spp"]), seed=int(job["seed"]))
    t2 = time.perf_counter()
    threads = dr.thread_count()
    # Mitsuba 3.9's EXR writer hangs without a worker thread: add one after the timed part.
    if threads < 2:
        dr.set_thread_count(2)
    out = os.path.join(base, job["output"])
    mi.Bitmap(img).write(out)
    print(
        json.dumps(
            {
                "load_seconds": t1 - t0,
                "render_seconds": t2 - t1,
                "spp": int(job["spp"]),
                "threads": threads,
                "mitsuba": mi.__version__,
            }
        ),
        flush=True,
    )


if __name__ == "__main__":
    try:
        main(sys.argv)
    except Exception as e:  # one line on stderr, non-zero exit: brume reports it
        print(f"mitsuba_render.py: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(1)
