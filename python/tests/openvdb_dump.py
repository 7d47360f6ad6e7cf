"""Run with a Python whose OpenVDB binding imports (Debian's python3-openvdb: /usr/bin/python3):
dump a grid's active bounding box and its dense values over it, as OpenVDB itself reads them.

    /usr/bin/python3 openvdb_dump.py FILE.vdb GRID OUT.npy   → prints {"bbox": [[i, j, k], [i, j, k]]}

Exit code 3: the binding cannot read this grid type.
"""

import json
import sys

import numpy as np

try:
    import pyopenvdb as vdb
except ImportError:  # newer bindings
    import openvdb as vdb

path, name, out = sys.argv[1:4]
try:
    grid = vdb.read(path, name)
except TypeError as e:  # a grid type the binding does not wrap (double grids in 10.0)
    print(e)
    sys.exit(3)
lo, hi = grid.evalActiveVoxelBoundingBox()
shape = tuple(h - l + 1 for l, h in zip(lo, hi))
dtype = {"float": np.float32, "double": np.float64, "int32": np.int32, "int64": np.int64, "bool": np.bool_}
vt = grid.valueTypeName
if vt.startswith("vec3"):
    arr = np.zeros(shape + (3,), dtype=np.float32 if vt == "vec3s" else np.float64)
else:
    arr = np.zeros(shape, dtype=dtype.get(vt, np.float64))
grid.copyToArray(arr, ijk=lo)
np.save(out, arr)
print(json.dumps({"bbox": [list(lo), list(hi)], "value_type": vt}))
