"""Raw scans (a bare array of samples, x fastest) as brume loads them."""

from __future__ import annotations

import os
from typing import Sequence, Union

from . import _brume
from .nrrd import Volume

__all__ = ["open", "Volume"]


def open(  # noqa: A001
    path: Union[str, "os.PathLike[str]"],
    dims: Sequence[int],
    kind: str,
    *,
    endian: str = "little",
    spacing: Sequence[float] = (1.0, 1.0, 1.0),
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    header_bytes: int = 0,
) -> Volume:
    """Load a raw scan: ``dims`` samples per axis, ``kind`` one of u8, i8, u16, i16, u32, i32,
    f32, f64; the file length must match exactly."""
    return Volume(
        _brume.raw_open(
            os.fspath(path),
            list(dims),
            kind,
            endian=endian,
            spacing=list(spacing),
            origin=list(origin),
            header_bytes=header_bytes,
        )
    )
