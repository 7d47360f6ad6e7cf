"""OpenVDB files through brume's own safe reader (file versions 222–224; float, half, double,
int32, int64, bool, mask, Vec3s, Vec3d grids). No OpenVDB build needed.

    f = brume.vdb.open("smoke.vdb")
    f.grids                     # names
    f.info                      # what `brume info --json` prints, as a dict
    g = f["density"]
    values, index_to_world = g.to_numpy()
    g.probe([10, 20, 30])       # the voxel's value as OpenVDB reports it
    g.sample([[0.0, 1.0, 2.0]]) # trilinear, world space, as brume renders it
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from . import _brume
from ._volume import Dense, GridBase, Leaves, _array, _ijk

__all__ = ["open", "VdbFile", "Grid"]


class Grid(GridBase):
    """One decoded grid of a ``.vdb`` file."""

    def __init__(self, native: "_brume.VdbGrid", metadata: Optional[Dict[str, Any]] = None) -> None:
        self._native = native
        self._metadata = metadata

    value_type = property(lambda self: self._native.value_type, doc="OpenVDB value type.")
    dtype = property(lambda self: np.dtype(self._native.dtype), doc="numpy dtype of the values.")
    components = property(lambda self: self._native.components, doc="1, or 3 for vector grids.")
    grid_class = property(lambda self: self._native.grid_class, doc="fog volume, level set, …")
    background = property(lambda self: self._native.background, doc="The background value (text).")
    active_voxel_count = property(lambda self: self._native.active_voxel_count)
    leaf_count = property(lambda self: self._native.leaf_count)
    saved_as_half = property(lambda self: self._native.saved_as_half)

    @property
    def metadata(self) -> Dict[str, Any]:
        """This grid's entry of ``brume info --json`` (decodes the file's grids once)."""
        return self._metadata if self._metadata is not None else {}

    def leaves(self) -> Leaves:
        """The leaf nodes: origins, 8³ value blocks and active masks (OpenVDB's sparse data)."""
        o, v, a = self._native.leaves()
        return Leaves(_array(o), _array(v), _array(a))

    def probe(self, ijk: Any) -> Any:
        """Values at voxel indices ((3,) or N×3 ints) as OpenVDB reports them: active or
        inactive voxels, tiles, and the background outside the tree. Indices outside the int32
        range, non-integers (10.9), NaN and infinities raise ``ValueError``; a non-numeric
        dtype (bool, complex, str) ``TypeError``."""
        p, single = _ijk(ijk)
        v, _active = self._native.probe(p.tobytes())
        out = _array(v)
        return out[0] if single else out

    def probe_active(self, ijk: Any) -> Any:
        """Whether the voxels at ``ijk`` are active."""
        p, single = _ijk(ijk)
        _v, a = self._native.probe(p.tobytes())
        out = _array(a)
        return out[0] if single else out

    def __repr__(self) -> str:
        return f"<brume.vdb.Grid '{self.name}' {self.value_type}, {self.active_voxel_count} active voxels>"


class VdbFile:
    """An opened ``.vdb`` file: header and grid descriptors; grids decode on access."""

    def __init__(self, native: "_brume.VdbFile") -> None:
        self._native = native
        self._info: Optional[Dict[str, Any]] = None

    path = property(lambda self: self._native.path)
    file_version = property(lambda self: self._native.file_version)
    library_version = property(lambda self: self._native.library_version)

    @property
    def grids(self) -> List[str]:
        """Grid names in file order."""
        return self._native.grid_names()

    @property
    def info(self) -> Dict[str, Any]:
        """What ``brume info --json`` prints for the file (computed once)."""
        if self._info is None:
            self._info = json.loads(self._native.info_json())
        return self._info

    def grid_info(self) -> List[Dict[str, Any]]:
        """Per grid, its ``brume info --json`` entry (name, value type, class, transform,
        bounding boxes, counts, brume's bricks, tiles, value range and memory)."""
        return list(self.info["grids"])

    def __getitem__(self, name: str) -> Grid:
        if name not in self.grids:
            raise KeyError(f"{self.path}: no grid named {name!r} (grids: {', '.join(self.grids)})")
        meta = None
        if self._info is not None:
            meta = next((g for g in self._info["grids"] if g["name"] == name), None)
        return Grid(self._native.grid(name), meta)

    def __iter__(self):
        return iter(self.grids)

    def __len__(self) -> int:
        return len(self.grids)

    def __repr__(self) -> str:
        return f"<brume.vdb.VdbFile {self.path!r} grids={self.grids}>"


def open(path: Union[str, "os.PathLike[str]"]) -> VdbFile:  # noqa: A001 (mirrors builtins.open)
    """Open a ``.vdb`` file (reads the header and grid descriptors only). Raises
    :class:`brume.FormatError` for a malformed file, never crashes."""
    return VdbFile(_brume.vdb_open(os.fspath(path)))
