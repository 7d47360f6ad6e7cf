#!/usr/bin/python3
"""Writes scenes/data/smoke_plume.vdb: a small procedural smoke plume (density only), made with the
real OpenVDB library (Debian's python3-openvdb; run with /usr/bin/python3 from this folder).

A column rising from a source near the floor, widening with height, with value-noise turbulence
and a soft top; voxel size 1/32 world units; saved as half floats with OpenVDB's default blosc
compression and active-mask; only voxels with density > 0.004 are active. Licence: the same as
brume (written for brume, no external data).
"""
import math

import pyopenvdb as vdb

N = (40, 80, 40)  # voxels in x, y, z
VOXEL = 1.0 / 32.0


def hash3(i, j, k, seed):
    h = (i * 73856093) ^ (j * 19349663) ^ (k * 83492791) ^ (seed * 2654435761)
    h = (h ^ (h >> 13)) * 1274126177 & 0xFFFFFFFF
    return ((h ^ (h >> 16)) & 0xFFFF) / 65535.0


def smooth(t):
    return t * t * (3 - 2 * t)


def noise(x, y, z, seed):
    i, j, k = math.floor(x), math.floor(y), math.floor(z)
    fx, fy, fz = smooth(x - i), smooth(y - j), smooth(z - k)
    v = 0.0
    for di in (0, 1):
        for dj in (0, 1):
            for dk in (0, 1):
                w = (fx if di else 1 - fx) * (fy if dj else 1 - fy) * (fz if dk else 1 - fz)
                v += w * hash3(i + di, j + dj, k + dk, seed)
    return 2 * v - 1


def fbm(x, y, z):
    return sum(0.5 ** o * noise(x * 2 ** o, y * 2 ** o, z * 2 ** o, 17 + o) for o in range(3))


grid = vdb.FloatGrid()
grid.name = "density"
grid.gridClass = vdb.GridClass.FOG_VOLUME
grid.transform = vdb.createLinearTransform(voxelSize=VOXEL)
acc = grid.getAccessor()
cx, cz = N[0] / 2, N[2] / 2
for i in range(N[0]):
    for j in range(N[1]):
        h = j / N[1]
        for k in range(N[2]):
            # The column drifts and widens as it rises.
            sx = cx + 6 * math.sin(3.0 * h) * h
            sz = cz + 4 * math.cos(2.0 * h) * h
            r = math.hypot(i - sx, k - sz)
            width = 3.0 + 11.0 * h
            turb = fbm(i / 9.0, j / 9.0 - 0.3 * h, k / 9.0)
            d = math.exp(-(r / width) ** 2) * (1.0 + 0.9 * turb) * smooth(min(1.0, j / 6.0)) * smooth(max(0.0, min(1.0, (1.0 - h) / 0.25)))
            if d > 0.004:
                acc.setValueOn((i, j, k), min(d, 1.5))
grid.saveFloatAsHalf = True
vdb.write("smoke_plume.vdb", grids=[grid])
print("active voxels", grid.activeVoxelCount())
