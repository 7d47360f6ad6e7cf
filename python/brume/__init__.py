"""brume: a physically based renderer for participating media, from Python.

    import brume
    scene = brume.load_file("scenes/smoke.toml")            # or brume.load_dict({...})
    result = brume.render(scene, spp=64, threads=2)
    result.rgb                                              # H×W×3 float32 numpy array
    result.write_exr("smoke.exr")

    f = brume.vdb.open("smoke.vdb")                         # brume's own safe OpenVDB reader
    values, index_to_world = f["density"].to_numpy()

The Rust library is the single implementation; this package only translates. A dict scene is
the TOML structure as dicts and lists and goes through the same parse → validate → build path
as a file (errors: :class:`SceneError` with the key path). Wherever a grid source is expected,
``{"type": "array", "data": ndarray, "origin": ..., "spacing": ...}`` takes a numpy array,
``data[i, j, k]`` being the sample at ``origin + spacing * (i, j, k)``.
"""

from __future__ import annotations

import operator
import os
from typing import Any, Callable, Dict, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _brume
from ._brume import (
    AOV_NAMES,
    BrumeError,
    FormatError,
    MemoryBudgetError,
    Scene,
    SceneError,
    __version__,
)
from . import nrrd, raw, vdb

__all__ = [
    "AOV_NAMES",
    "BrumeError",
    "FormatError",
    "MemoryBudgetError",
    "RenderResult",
    "Scene",
    "SceneError",
    "from_numpy",
    "load_dict",
    "load_file",
    "nrrd",
    "raw",
    "render",
    "vdb",
    "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]


def load_file(
    path: PathLike,
    *,
    pbrt_lenient: bool = False,
    max_memory: Optional[int] = None,
    sanitize: bool = False,
) -> Scene:
    """Read, validate and build a scene file: brume TOML, or pbrt-v4 when it ends in ``.pbrt``.

    ``pbrt_lenient`` turns unsupported pbrt constructs into warnings (``scene.warnings``);
    ``max_memory`` (bytes) bounds the grids and film; ``sanitize`` replaces NaN, ±Inf and
    negative densities by 0. Raises :class:`SceneError` (with ``key`` and ``line``),
    :class:`FormatError` for malformed data files, :class:`MemoryBudgetError` (a
    ``MemoryError``) when a grid or the film would not fit the budget,
    ``FileNotFoundError``/``OSError``.
    """
    return _brume.load_file(
        os.fspath(path), pbrt_lenient=pbrt_lenient, max_memory=max_memory, sanitize=sanitize
    )


def _real_array(data: Any, refuse: Callable[[type, str], BaseException]) -> np.ndarray:
    """``data`` as a 3-D array of a real dtype, not copied when it already is one (its shape
    is checked against the budget before any float32 copy is made). ``refuse(type, message)``
    makes the exception."""
    try:
        a = np.asarray(data)
    except (TypeError, ValueError) as e:
        raise refuse(ValueError, f"cannot be read as an array: {e}") from None
    if a.dtype.kind == "O":
        # Python objects (e.g. a ragged list, or Decimal values): numbers or nothing.
        try:
            a = a.astype(np.float64)
        except (TypeError, ValueError) as e:
            raise refuse(TypeError, f"holds values that are not real numbers: {e}") from None
    if a.dtype.kind == "c":
        raise refuse(
            TypeError,
            f"is a complex array ({a.dtype}); brume grids hold real values: pass .real or abs()",
        )
    if a.dtype.kind not in "biuf":
        raise refuse(TypeError, f"must hold real numbers, got dtype {a.dtype}")
    if a.ndim != 3 or 0 in a.shape:
        raise refuse(ValueError, f"must be a non-empty 3-D array [i, j, k], got shape {a.shape}")
    return a


def _copy_bytes(a: np.ndarray) -> int:
    """Bytes held while ``a`` becomes a grid: the library's float32 copy, and ours when ``a``
    is not float32 with x fastest already."""
    n = int(np.prod(a.shape, dtype=np.uint64)) * 4
    own = a.dtype == np.float32 and a.dtype.isnative and a.flags.f_contiguous
    return n if own else 2 * n


def _samples(a: np.ndarray) -> Tuple[Tuple[int, int, int], np.ndarray]:
    """(shape, C-contiguous float32 samples with x fastest) for the native loader: data[i, j,
    k] is sample (i, j, k), and the library takes x fastest, so a Fortran-order array, seen
    transposed."""
    fortran = np.asfortranarray(a, dtype=np.float32)
    return (int(a.shape[0]), int(a.shape[1]), int(a.shape[2])), fortran.T


def from_numpy(
    data: Any,
    *,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    spacing: Sequence[float] = (1.0, 1.0, 1.0),
    storage: str = "f32",
    max_memory: Optional[int] = None,
) -> "nrrd.Volume":
    """The brume grid that ``{"type": "array", "data": data, ...}`` in :func:`load_dict`
    builds, as a :class:`brume.nrrd.Volume` (``to_numpy``, ``probe``, ``sample``, ``leaves``).

    ``data[i, j, k]`` is the sample at ``origin + spacing * (i, j, k)``: a 3-D array of a real
    dtype (bool, integers, floats; converted to float32; complex arrays raise ``TypeError``);
    ``storage`` is ``"f32"`` or ``"f16"`` (half floats, as the renderer would hold them).
    Reading it back shows what the renderer sees: ``to_numpy()`` covers whole 8³ bricks, so the
    array sits inside it at ``-index_bbox[0]``, zeros around it.

    ``max_memory`` (bytes; default: the machine's memory, or the process's limit when lower)
    bounds the copies and the grid, checked from the shape before anything is copied or
    allocated: :class:`MemoryBudgetError` (a ``MemoryError``) when they do not fit.
    """
    a = _real_array(data, lambda t, m: t(f"data {m}"))
    _brume.check_memory([("data", _copy_bytes(a))], max_memory)
    shape, samples = _samples(a)
    native = _brume.array_volume(
        list(shape),
        samples,
        origin=[float(x) for x in origin],
        spacing=[float(x) for x in spacing],
        storage=storage,
        max_memory=max_memory,
    )
    return nrrd.Volume(native)


def _scene_error(key: str, message: str) -> SceneError:
    e = SceneError(f"key `{key}`: {message}")
    e.key, e.line, e.file, e.message = key, None, None, message
    return e


def load_dict(
    scene: Mapping[str, Any],
    *,
    base_dir: Optional[PathLike] = None,
    max_memory: Optional[int] = None,
    sanitize: bool = False,
) -> Scene:
    """Build a scene from a dict with the structure of a TOML scene file.

    Tables are dicts, arrays of tables (``[[medium]]``) lists of dicts, values str, int, float,
    bool, lists or numpy arrays; a ``None`` value means "not given". A grid source
    ``{"type": "array", "data": ndarray, "origin": [x, y, z], "spacing": [dx, dy, dz]}`` takes
    a 3-D numpy array (any real dtype, converted to float32; complex arrays are refused).
    Relative paths resolve against ``base_dir`` (default: the current folder).

    Errors: :class:`SceneError` whose ``key`` is the key path (``medium[0].sigma_a``; NaN or
    negative values in an array name ``grids.NAME``), also for a dict or list that contains
    itself or is nested more than 64 deep; :class:`MemoryBudgetError` (a ``MemoryError``) when
    the arrays, a grid or the film would not fit the budget (``max_memory`` in bytes, else the
    dict's ``render.max_memory``, else the machine's or the process's memory) — the arrays'
    copies are checked from their shapes before anything is copied.
    """
    if not isinstance(scene, Mapping):
        raise TypeError(f"load_dict takes a dict, got {type(scene).__name__}")
    scene = dict(scene)
    found: Dict[str, np.ndarray] = {}
    grids = scene.get("grids")
    if isinstance(grids, Mapping):
        grids = dict(grids)
        for name, src in grids.items():
            if isinstance(src, Mapping) and src.get("type") == "array" and "data" in src:
                key = f"grids.{name}.data"
                src = dict(src)
                if not isinstance(src["data"], str):
                    found[key] = _real_array(src["data"], lambda t, m: _scene_error(key, m))
                    src["data"] = key
                grids[name] = src
        scene["grids"] = grids
    render_table = scene.get("render")
    _brume.check_memory(
        [(k, _copy_bytes(a)) for k, a in found.items()],
        max_memory,
        render_table.get("max_memory") if isinstance(render_table, Mapping) else None,
    )
    arrays = {k: _samples(a) for k, a in found.items()}
    return _brume.load_dict(
        scene,
        arrays,
        None if base_dir is None else os.fspath(base_dir),
        max_memory=max_memory,
        sanitize=sanitize,
    )


def _as_scene(scene: Union[Scene, Mapping[str, Any], PathLike]) -> Scene:
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, Mapping):
        return load_dict(scene)
    return load_file(scene)


class RenderResult:
    """A finished (or stopped) render.

    Arrays (numpy, row-major, top row first): ``rgb`` (H×W×3 float32, linear), ``alpha``
    (H×W), ``stderr`` (H×W×3, the per-pixel standard error of ``rgb``), ``aovs`` (dict:
    ``depth`` H×W, NaN where the camera ray met nothing; ``albedo`` and ``transmittance``
    H×W×3). Summary: ``spp`` (reached; the mean for adaptive renders), ``spp_requested``,
    ``seconds``, ``samples``, ``rel_rmse`` (estimated relative RMSE of the image),
    ``rel_rmse_medium``, ``lookups_per_sample``, ``interrupted``, ``reached_target``,
    ``nonfinite``.
    """

    def __init__(self, native: "_brume.RenderOutput") -> None:
        self._native = native
        w, h = native.resolution
        planes = {name: np.frombuffer(b, dtype=np.float32).reshape(h, w) for name, b in native.planes()}
        self.rgb: np.ndarray = np.stack([planes["R"], planes["G"], planes["B"]], axis=-1)
        self.alpha: np.ndarray = planes["A"].copy()
        self.stderr: np.ndarray = np.stack(
            [planes["stderr.R"], planes["stderr.G"], planes["stderr.B"]], axis=-1
        )
        self.aovs: Dict[str, np.ndarray] = {}
        for a in native.aov_names:
            if a == "depth":
                self.aovs[a] = planes["depth.Z"].copy()
            else:
                self.aovs[a] = np.stack([planes[f"{a}.{c}"] for c in "RGB"], axis=-1)

    spp = property(lambda self: self._native.spp, doc="Samples per pixel reached.")
    spp_requested = property(lambda self: self._native.spp_requested, doc="Samples per pixel asked for.")
    seconds = property(lambda self: self._native.seconds, doc="Seconds the render loop took.")
    samples = property(lambda self: self._native.samples, doc="Camera samples taken.")
    seed = property(lambda self: self._native.seed, doc="The seed used.")
    rel_rmse = property(lambda self: self._native.rel_rmse, doc="Estimated relative RMSE of the image.")
    rel_rmse_medium = property(
        lambda self: self._native.rel_rmse_medium,
        doc="Estimated relative RMSE over the pixels that see a medium or surface.",
    )
    lookups_per_sample = property(
        lambda self: self._native.lookups_per_sample, doc="Medium lookups per camera sample."
    )
    interrupted = property(lambda self: self._native.interrupted, doc="Stopped before reaching spp.")
    reached_target = property(lambda self: self._native.reached_target, doc="target_error was reached.")
    nonfinite = property(lambda self: self._native.nonfinite, doc="NaN/Inf samples, added as zero.")

    def write_exr(self, path: PathLike) -> None:
        """Write the linear EXR the CLI writes (RGBA, ``stderr`` and AOV layers, ``brume/*``
        header attributes), atomically."""
        self._native.write_exr(os.fspath(path))

    def write_png(self, path: PathLike) -> None:
        """Write the tone-mapped PNG preview (the scene's ``[film]`` exposure and tone map)."""
        self._native.write_png(os.fspath(path))

    def __repr__(self) -> str:
        return repr(self._native)


def render(
    scene: Union[Scene, Mapping[str, Any], PathLike],
    *,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    time_limit: Optional[float] = None,
    target_error: Optional[float] = None,
    adaptive: bool = False,
    aovs: Union[str, Sequence[str]] = (),
    progress: Optional[Callable[[int, int], Any]] = None,
    resolution: Optional[Tuple[int, int]] = None,
) -> RenderResult:
    """Render a scene (a :class:`Scene`, a dict, or a path) and return a :class:`RenderResult`.

    ``spp`` and ``seed`` default to the scene's ``[render]`` values; ``threads`` to all cores
    (the image does not depend on it); ``time_limit`` (seconds) and ``target_error`` (relative
    RMSE) stop at a pass boundary; ``adaptive`` spends samples where the error is highest;
    ``aovs`` is a subset of ``AOV_NAMES`` (path integrator): a list, one name or a
    comma-separated string (``"depth"``, ``"depth,albedo"``). ``resolution=(width, height)``
    renders at another image size, as ``film.resolution`` would (each side 1…65536; the scene
    object is unchanged). ``progress(spp_done, spp_total)`` is called from this thread as
    passes finish.

    The GIL is released while rendering. Ctrl-C stops the render at the next pass boundary and
    raises ``KeyboardInterrupt`` with the partial result as ``exc.result`` (a
    :class:`RenderResult`); an exception raised by ``progress`` stops it the same way.
    """
    s = _as_scene(scene)
    if isinstance(aovs, str):
        aovs = [a.strip() for a in aovs.split(",") if a.strip()]
    size = None
    if resolution is not None:
        if isinstance(resolution, (str, bytes)) or len(resolution) != 2:
            raise TypeError(f"resolution must be (width, height), got {resolution!r}")
        try:
            size = tuple(operator.index(x) for x in resolution)
        except TypeError:
            raise TypeError(f"resolution must be two integers, got {resolution!r}") from None
        if not all(1 <= x <= 65536 for x in size):
            raise ValueError(f"resolution: each side must be in 1..=65536, got {size}")
    try:
        native = _brume.render(
            s,
            spp=spp,
            seed=seed,
            threads=threads,
            time_limit=time_limit,
            target_error=target_error,
            adaptive=adaptive,
            aovs=list(aovs),
            progress=progress,
            resolution=size,
        )
    except BaseException as e:
        partial = getattr(e, "result", None)
        if isinstance(partial, _brume.RenderOutput):
            e.result = RenderResult(partial)
        raise
    return RenderResult(native)
