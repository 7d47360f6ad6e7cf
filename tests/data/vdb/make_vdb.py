#!/usr/bin/python3
"""Writes brume's pyopenvdb-made test files (float fog with tiles, Vec3s saved as half) and a JSON
dump of what OpenVDB reads back from each (same layout as make_vdb.cpp's dumps).

Run from this directory with Debian's python3-openvdb:  /usr/bin/python3 make_vdb.py
The Python binding cannot make double/int/Vec3d/mask grids or choose the compression: make_vdb.cpp
covers those.
"""
import json
import math

import pyopenvdb as vdb


def val(v):
    if isinstance(v, tuple):
        return [val(x) for x in v]
    if isinstance(v, float) and (math.isnan(v) or math.isinf(v)):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return v


def dump(grid):
    acc = grid.getConstAccessor()
    pts = []
    lo, hi = grid.evalActiveVoxelBoundingBox()
    for item in grid.iterAllValues():
        if item["depth"] < 3 and item["active"]:  # active tiles: corners
            pts.append((item["min"], "tile_on_depth%d" % item["depth"]))
            pts.append((item["max"], "tile_on_depth%d" % item["depth"]))
    for p in [(-1, -1, -1), (10**6, 5, -10**6), (lo[0] - 1, lo[1], lo[2]), (hi[0] + 1, hi[1], hi[2])]:
        pts.append((p, "far"))
    for i in range(lo[0], min(hi[0], lo[0] + 40) + 1, 3):
        for j in range(lo[1], min(hi[1], lo[1] + 20) + 1, 2):
            for k in range(lo[2], min(hi[2], lo[2] + 20) + 1, 3):
                pts.append(((i, j, k), "bbox_grid"))
    pts = pts[:400]
    xf = grid.transform
    return {
        "name": grid.name,
        "value_type": grid.valueTypeName,
        "grid_class": grid.gridClass,
        "background": val(grid.background),
        "active_voxel_count": grid.activeVoxelCount(),
        "leaf_count": grid.leafCount(),
        "index_bbox": [list(lo), list(hi)],
        "index_to_world": [
            {"ijk": list(c), "xyz": list(xf.indexToWorld(c))} for c in [(0, 0, 0), (1, 2, 3), (10, -5, 7)]
        ],
        "samples": [
            {"ijk": list(c), "value": val(acc.getValue(c)), "active": acc.isValueOn(c), "kind": kind}
            for c, kind in pts
        ],
    }


def write(stem, grids):
    vdb.write(stem + ".vdb", grids=grids)
    back, meta = vdb.readAll(stem + ".vdb")
    out = {"file": stem + ".vdb", "generator": "make_vdb.py (pyopenvdb %s)" % vdb.LIBRARY_VERSION.__str__(),
           "file_metadata": {}, "grids": [dump(g) for g in back]}
    with open(stem + ".json", "w") as f:
        json.dump(out, f, indent=0)


def main():
    fog = vdb.FloatGrid(0.0)
    fog.name = "density"
    fog.gridClass = vdb.GridClass.FOG_VOLUME
    fog.transform = vdb.createLinearTransform(voxelSize=0.1)
    acc = fog.getAccessor()
    for i in range(0, 20):
        for j in range(0, 12):
            for k in range(0, 9):
                acc.setValueOn((i, j, k), ((i * 7 + j * 3 + k) % 11) / 11.0)
    fog.fill((128, 0, 0), (255, 127, 127), 0.25, True)  # a 128^3 tile
    fog.fill((24, 0, 0), (31, 7, 7), 0.5, True)  # an 8^3 tile
    vel = vdb.Vec3SGrid((0.0, 0.0, 0.0))
    vel.name = "velocity"
    vel.saveFloatAsHalf = True
    vel.transform = vdb.createLinearTransform(voxelSize=0.1)
    acc = vel.getAccessor()
    for i in range(0, 10):
        for j in range(0, 10):
            acc.setValueOn((i, j, 2), (i * 0.1, -j * 0.37, 1.0 / (1 + i + j)))
    write("py_fog_vel_half", [fog, vel])


if __name__ == "__main__":
    main()
