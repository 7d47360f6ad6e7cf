"""Shared wrappers of the native volume classes: numpy in, numpy out."""

from __future__ import annotations

from typing import Any, NamedTuple, Optional, Tuple

import numpy as np


def _array(t: Tuple[bytes, list, str]) -> np.ndarray:
    data, shape, dtype = t
    return np.frombuffer(bytearray(data), dtype=np.dtype(dtype)).reshape(shape)


class Dense(NamedTuple):
    """``values[i, j, k]`` is the voxel at index ``index_min + (i, j, k)``;
    ``index_to_world`` (4×4) maps the array index ``(i, j, k, 1)`` to world space."""

    values: np.ndarray
    index_to_world: np.ndarray


class Leaves(NamedTuple):
    """``origins`` (N×3 int32, multiples of 8) and ``values`` (N×8×8×8, ``[x, y, z]`` offsets
    from the origin); ``active`` (N×8×8×8 bool) for VDB grids, else None."""

    origins: np.ndarray
    values: np.ndarray
    active: Optional[np.ndarray]


_I32 = np.iinfo(np.int32)


def _ijk(ijk: Any) -> Tuple[np.ndarray, bool]:
    """Index points as an N×3 int32 array (and whether one point was given). Integers, and
    floats with integer values, within the int32 range of voxel indices; anything else raises
    (``ValueError`` for a value out of range, not an integer, NaN or infinite, ``TypeError`` for
    a non-numeric dtype), never wraps or truncates."""
    a = np.asarray(ijk)
    if a.dtype.kind == "O":
        # Python integers beyond int64, or mixed objects.
        items = a.ravel().tolist()
        for x in items:
            if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
                raise TypeError(f"ijk must be integers, got {x!r}")
            if isinstance(x, (int, np.integer)) and not _I32.min <= x <= _I32.max:
                raise ValueError(f"ijk value {x} is outside the int32 range of voxel indices")
        a = np.array(items, dtype=np.float64).reshape(a.shape)
    kind = a.dtype.kind
    if kind in "iu":
        if a.size and (a.min() < _I32.min or a.max() > _I32.max):
            bad = a.min() if a.min() < _I32.min else a.max()
            raise ValueError(f"ijk value {bad} is outside the int32 range of voxel indices")
    elif kind == "f":
        if not np.isfinite(a).all():
            raise ValueError(f"ijk must be finite integers, got {a[~np.isfinite(a)][0]}")
        frac = a != np.floor(a)
        if frac.any():
            raise ValueError(f"ijk must be integers, got {a[frac][0]}")
        if a.size and (a.min() < _I32.min or a.max() > _I32.max):
            bad = a.min() if a.min() < _I32.min else a.max()
            raise ValueError(f"ijk value {bad:.0f} is outside the int32 range of voxel indices")
    else:
        raise TypeError(f"ijk must be integers, got dtype {a.dtype}")
    single = a.ndim == 1
    a = np.ascontiguousarray(np.atleast_2d(a).astype(np.int32))
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"ijk must be (3,) or N×3 integers, got shape {np.shape(ijk)}")
    return a, single


def _points(points: Any) -> Tuple[np.ndarray, bool]:
    a = np.asarray(points, dtype=np.float64)
    single = a.ndim == 1
    a = np.ascontiguousarray(np.atleast_2d(a))
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"points must be (3,) or N×3 numbers, got shape {np.shape(points)}")
    return a, single


def dense(native: Any) -> Dense:
    values = _array(native.dense())
    m = np.array(native.index_to_world, dtype=np.float64)
    bbox = native.index_bbox
    if bbox is not None:
        shift = np.eye(4)
        shift[:3, 3] = bbox[0]
        m = m @ shift
    return Dense(values, m)


class GridBase:
    """What every volume grid offers (VDB grids, NRRD and raw volumes)."""

    _native: Any

    @property
    def name(self) -> str:
        return self._native.name

    @property
    def index_to_world(self) -> np.ndarray:
        """4×4 matrix mapping voxel indices ``(i, j, k, 1)`` to world space."""
        return np.array(self._native.index_to_world, dtype=np.float64)

    @property
    def index_bbox(self) -> Optional[Tuple[Tuple[int, int, int], Tuple[int, int, int]]]:
        """Inclusive ``(min, max)`` voxel indices of the active region, or None."""
        b = self._native.index_bbox
        return None if b is None else (tuple(b[0]), tuple(b[1]))

    def to_numpy(self) -> Dense:
        """The values over the active bounding box, dense, and the array-index→world map."""
        return dense(self._native)

    def sample(self, points: Any) -> np.ndarray:
        """Trilinear values at world points (N×3, or one point), as brume renders them; NaN at
        a point with a NaN or infinite coordinate (not a point: the background value there
        would look like empty space)."""
        p, single = _points(points)
        out = _array(self._native.sample(p.tobytes()))
        return out[0] if single else out
