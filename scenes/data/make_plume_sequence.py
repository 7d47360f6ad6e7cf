#!/usr/bin/python3
"""Writes scenes/data/plume/plume.0001.vdb … plume.0004.vdb: a short procedural smoke sequence
(a rising, widening puff over a steady column) with a density grid and a Vec3s velocity grid
`vel` (world units per second at 24 fps), made with the real OpenVDB library (Debian's
python3-openvdb; run with /usr/bin/python3 from scenes/data).

The velocity is analytic — a rise of RISE units/s, growing with height, plus a radial spread and a
swirl about the column's axis — and the density is advected by it between frames (the puff's
centre follows the rise), so consecutive frames differ where the velocity says they should.
Voxel size 1/24 world units; half floats, blosc compression; only voxels with density > 0.01
are active and carry a velocity. Licence: the same as brume (written for brume, no data from
elsewhere).
"""
import math

import pyopenvdb as vdb

N = (24, 48, 24)  # voxels in x, y, z
VOXEL = 1.0 / 24.0
FPS = 24.0
RISE = 1.2  # units per second at the base
SPREAD = 0.25  # radial units per second per unit of radius
SWIRL = 1.5  # radians per second


def velocity(x, y, z, cx, cz):
    dx, dz = x - cx, z - cz
    up = RISE * (1.0 + 0.5 * y)
    return (SPREAD * dx - SWIRL * dz, up, SPREAD * dz + SWIRL * dx)


def smooth(t):
    t = max(0.0, min(1.0, t))
    return t * t * (3 - 2 * t)


def frame(f):
    t = (f - 1) / FPS
    cx, cz = N[0] * VOXEL / 2, N[2] * VOXEL / 2
    # The puff's centre rises with the flow (dy/dt = RISE·(1 + y/2) ⇒ y(t) = (y0 + 2)·e^{RISE·t/2} − 2).
    y0 = 0.45
    yc = (y0 + 2.0) * math.exp(RISE * t / 2.0) - 2.0
    rc = 0.16 * math.exp(SPREAD * t)
    dens = vdb.FloatGrid()
    dens.name = "density"
    dens.gridClass = vdb.GridClass.FOG_VOLUME
    dens.transform = vdb.createLinearTransform(voxelSize=VOXEL)
    vel = vdb.Vec3SGrid()
    vel.name = "vel"
    vel.transform = vdb.createLinearTransform(voxelSize=VOXEL)
    da, va = dens.getAccessor(), vel.getAccessor()
    for i in range(N[0]):
        for j in range(N[1]):
            for k in range(N[2]):
                x, y, z = (i + 0.5) * VOXEL, (j + 0.5) * VOXEL, (k + 0.5) * VOXEL
                r = math.hypot(x - cx, z - cz)
                column = 0.6 * math.exp(-((r / (0.05 + 0.06 * y)) ** 2)) * smooth(y / 0.15) * smooth((0.7 - y) / 0.3)
                puff = 1.2 * math.exp(-((r / rc) ** 2 + ((y - yc) / (0.8 * rc)) ** 2))
                d = column + puff
                if d > 0.01:
                    da.setValueOn((i, j, k), min(d, 1.5))
                    va.setValueOn((i, j, k), velocity(x, y, z, cx, cz))
    dens.saveFloatAsHalf = True
    vel.saveFloatAsHalf = True
    name = "plume/plume.%04d.vdb" % f
    vdb.write(name, grids=[dens, vel])
    print(name, "active voxels", dens.activeVoxelCount())


for f in range(1, 5):
    frame(f)
