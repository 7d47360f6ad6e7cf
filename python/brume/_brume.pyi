"""Type hints of the native module ``brume._brume`` (Rust, pyo3). Use the ``brume`` package:
it wraps these in numpy arrays and Python classes."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

# (bytes, shape, numpy dtype name) of an array handed to the Python half.
_Array = Tuple[bytes, List[int], str]
_Matrix = List[List[float]]
_BBox = Optional[Tuple[List[int], List[int]]]

__version__: str
AOV_NAMES: List[str]

class BrumeError(Exception):
    """Base class of brume's errors."""

class SceneError(BrumeError):
    """A scene (file or dict) is malformed or out of range."""

    key: str
    """The key path, e.g. ``medium[0].sigma_a`` (``""`` when the error is not about one key)."""
    line: Optional[int]
    """1-based line in the file; None for dicts."""
    file: Optional[str]
    """The scene file; None for dicts."""
    message: str
    """The message without the file, line and key."""

class FormatError(BrumeError):
    """A data file (VDB, NRRD, raw, EXR) is malformed or unsupported."""

class MemoryBudgetError(BrumeError, MemoryError):
    """An array, grid or film would not fit the memory budget (``max_memory``,
    ``render.max_memory``, else the machine's or the process's memory); refused before it is
    allocated, whatever the source (scene file, dict, array, VDB)."""

    key: str
    """The scene key (``grids.NAME``, ``grids.NAME.data``, ``film.resolution``) or ``""``."""
    line: Optional[int]
    file: Optional[str]
    """The scene or data file; None for dicts and arrays."""
    message: str

class Scene:
    """A built, immutable scene."""

    @property
    def name(self) -> str: ...
    @property
    def resolution(self) -> Tuple[int, int]: ...
    @property
    def spp(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def source(self) -> str: ...
    @property
    def warnings(self) -> List[str]: ...

def load_file(
    path: str, *, pbrt_lenient: bool = False, max_memory: Optional[int] = None, sanitize: bool = False
) -> Scene: ...
def check_memory(
    items: Sequence[Tuple[str, int]], max_memory: Optional[int] = None, scene_limit: Any = None
) -> None:
    """Raises MemoryBudgetError when the ``(key, bytes)`` items do not fit the budget."""

def load_dict(
    scene: Dict[str, Any],
    arrays: Dict[str, Tuple[Tuple[int, int, int], Any]],
    base_dir: Optional[str] = None,
    *,
    max_memory: Optional[int] = None,
    sanitize: bool = False,
) -> Scene: ...

class RenderOutput:
    """A finished (or stopped) render, as the native module returns it."""

    spp: int
    spp_requested: int
    seconds: float
    samples: int
    nonfinite: int
    interrupted: bool
    reached_target: bool
    lookups: int
    collisions: int
    mean_tightness: float
    @property
    def resolution(self) -> Tuple[int, int]: ...
    @property
    def seed(self) -> int: ...
    @property
    def aov_names(self) -> List[str]: ...
    @property
    def rel_rmse(self) -> float: ...
    @property
    def rel_rmse_medium(self) -> float: ...
    @property
    def lookups_per_sample(self) -> float: ...
    def planes(self) -> List[Tuple[str, bytes]]: ...
    def write_exr(self, path: str) -> None: ...
    def write_png(self, path: str) -> None: ...

def render(
    scene: Scene,
    *,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    time_limit: Optional[float] = None,
    target_error: Optional[float] = None,
    adaptive: bool = False,
    aovs: Sequence[str] = ...,
    progress: Optional[Callable[[int, int], Any]] = None,
    resolution: Optional[Tuple[int, int]] = None,
) -> RenderOutput: ...

class VdbFile:
    @property
    def path(self) -> str: ...
    @property
    def file_version(self) -> int: ...
    @property
    def library_version(self) -> str: ...
    def grid_names(self) -> List[str]: ...
    def info_json(self) -> str: ...
    def grid(self, name: str) -> VdbGrid: ...

class VdbGrid:
    @property
    def name(self) -> str: ...
    @property
    def value_type(self) -> str: ...
    @property
    def dtype(self) -> str: ...
    @property
    def components(self) -> int: ...
    @property
    def grid_class(self) -> str: ...
    @property
    def saved_as_half(self) -> bool: ...
    @property
    def background(self) -> str: ...
    @property
    def index_to_world(self) -> _Matrix: ...
    @property
    def index_bbox(self) -> _BBox: ...
    @property
    def active_voxel_count(self) -> int: ...
    @property
    def leaf_count(self) -> int: ...
    def dense(self) -> _Array: ...
    def leaves(self) -> Tuple[_Array, _Array, _Array]: ...
    def probe(self, ijk: bytes) -> Tuple[_Array, _Array]: ...
    def sample(self, points: bytes) -> _Array:
        """Trilinear values at N×3 float64 points; NaN where a coordinate is NaN or infinite."""

class Volume:
    @property
    def name(self) -> str: ...
    @property
    def index_to_world(self) -> _Matrix: ...
    @property
    def index_bbox(self) -> _BBox: ...
    @property
    def value_range(self) -> Tuple[float, float]: ...
    def dense(self) -> _Array: ...
    def leaves(self) -> Tuple[_Array, _Array]: ...
    def probe(self, ijk: bytes) -> _Array: ...
    def sample(self, points: bytes) -> _Array:
        """Trilinear values at N×3 float64 points; NaN where a coordinate is NaN or infinite."""

def vdb_open(path: str) -> VdbFile: ...
def nrrd_open(path: str) -> Volume: ...
def raw_open(
    path: str,
    dims: Sequence[int],
    kind: str,
    *,
    endian: str = "little",
    spacing: Sequence[float] = ...,
    origin: Sequence[float] = ...,
    header_bytes: int = 0,
) -> Volume: ...
def array_volume(
    shape: Sequence[int],
    data: Any,
    *,
    origin: Sequence[float] = ...,
    spacing: Sequence[float] = ...,
    storage: str = "f32",
    max_memory: Optional[int] = None,
) -> Volume: ...
