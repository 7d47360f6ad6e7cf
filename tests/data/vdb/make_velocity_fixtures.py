#!/usr/bin/python3
"""Writes velocity_fields.vdb for tests/motion_blur.rs with the real OpenVDB library (Debian's
python3-openvdb; run with /usr/bin/python3 from this folder): on a 4³ block of voxels (voxel size
0.5), a Vec3s grid `vel` holding (i, 2j, -k) (index coordinates), the same values as a
staggered grid `mac` (class staggered), and Houdini-style split float grids `hv.x`, `hv.y`,
`hv.z`. Licence: the same as brume.
"""
import pyopenvdb as vdb

grids = []
vel = vdb.Vec3SGrid()
vel.name = "vel"
mac = vdb.Vec3SGrid()
mac.name = "mac"
mac.gridClass = vdb.GridClass.STAGGERED
split = [vdb.FloatGrid() for _ in range(3)]
for g, a in zip(split, "xyz"):
    g.name = "hv." + a
for g in [vel, mac] + split:
    g.transform = vdb.createLinearTransform(voxelSize=0.5)
accs = [g.getAccessor() for g in [vel, mac] + split]
for i in range(4):
    for j in range(4):
        for k in range(4):
            v = (float(i), 2.0 * j, -float(k))
            accs[0].setValueOn((i, j, k), v)
            accs[1].setValueOn((i, j, k), v)
            for c in range(3):
                accs[2 + c].setValueOn((i, j, k), v[c])
vdb.write("velocity_fields.vdb", grids=[vel, mac] + split)
