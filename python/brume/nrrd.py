"""NRRD volumes (``.nrrd``, ``.nhdr``) as brume loads them (float32, background 0)."""

from __future__ import annotations

import os
from typing import Any, Union

from . import _brume
from ._volume import GridBase, Leaves, _array, _ijk

__all__ = ["open", "Volume"]


class Volume(GridBase):
    """A scalar volume as a brume grid (NRRD or raw): ``to_numpy``, ``leaves``, ``probe``,
    ``sample``, ``index_to_world``, ``index_bbox``, ``value_range``."""

    def __init__(self, native: "_brume.Volume") -> None:
        self._native = native

    value_range = property(lambda self: self._native.value_range, doc="(min, max) of the values.")

    def leaves(self) -> Leaves:
        """The 8³ blocks holding anything but the background: origins and values."""
        o, v = self._native.leaves()
        return Leaves(_array(o), _array(v), None)

    def probe(self, ijk: Any) -> Any:
        """Values at voxel indices ((3,) or N×3 ints). Indices outside the int32 range,
        non-integers (10.9), NaN and infinities raise ``ValueError``; a non-numeric dtype
        ``TypeError``."""
        p, single = _ijk(ijk)
        out = _array(self._native.probe(p.tobytes()))
        return out[0] if single else out

    def __repr__(self) -> str:
        return f"<brume Volume bbox={self.index_bbox} range={self.value_range}>"


def open(path: Union[str, "os.PathLike[str]"]) -> Volume:  # noqa: A001
    """Load an NRRD file."""
    return Volume(_brume.nrrd_open(os.fspath(path)))
