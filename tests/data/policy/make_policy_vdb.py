#!/usr/bin/python3
"""Writes the small OpenVDB files of brume's input-policy and memory-budget tests.

Run from this directory with Debian's python3-openvdb:  /usr/bin/python3 make_policy_vdb.py

- bad_density.vdb, grid `density` (background 0): a 16³ block of 0.5 with 2 NaN, 1 +Inf, 1 -Inf
  and 3 negative (-0.25) voxels, plus one 8³ tile of -1 at (64, 0, 0): 8 bad values, one a tile;
  the first in x-slowest leaf order is the NaN at (1, 2, 3).
- bad_density.vdb, grid `nan_background`: background NaN and one voxel of 1 at (0, 0, 0): its
  leaf's 511 other (inactive) voxels hold the background, so 512 NaN including the background.
- ct.vdb, grid `ct`: Hounsfield-like values -1000 … 1000 over a 16³ block (finite, negative).
- leaves.vdb, grid `density`: a 32³ block of values in (0, 1]: 64 leaves.
"""
import pyopenvdb as vdb

nan, inf = float("nan"), float("inf")

d = vdb.FloatGrid(0.0)
d.name = "density"
a = d.getAccessor()
for i in range(16):
    for j in range(16):
        for k in range(16):
            a.setValueOn((i, j, k), 0.5)
a.setValueOn((1, 2, 3), nan)
a.setValueOn((9, 9, 9), nan)
a.setValueOn((4, 4, 4), inf)
a.setValueOn((5, 0, 0), -inf)
for p in [(2, 2, 2), (10, 1, 15), (15, 15, 15)]:
    a.setValueOn(p, -0.25)
d.fill((64, 0, 0), (71, 7, 7), -1.0, True)

b = vdb.FloatGrid(nan)
b.name = "nan_background"
b.getAccessor().setValueOn((0, 0, 0), 1.0)
vdb.write("bad_density.vdb", grids=[d, b])

ct = vdb.FloatGrid(-1000.0)
ct.name = "ct"
a = ct.getAccessor()
for i in range(16):
    for j in range(16):
        for k in range(16):
            a.setValueOn((i, j, k), -1000.0 + 2000.0 * ((i * 7 + j * 3 + k) % 16) / 15.0)
vdb.write("ct.vdb", grids=[ct])

l = vdb.FloatGrid(0.0)
l.name = "density"
a = l.getAccessor()
for i in range(32):
    for j in range(32):
        for k in range(32):
            a.setValueOn((i, j, k), 0.01 + ((i + 2 * j + 3 * k) % 97) / 97.0)
vdb.write("leaves.vdb", grids=[l])
