"""Scenes from dicts go through the same parse → validate → build path as files."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

import brume
from conftest import REPO

SCENE_TOML = """
name = "twin"
[render]
spp = 4
seed = 7
[film]
resolution = [24, 16]
[camera]
type = "perspective"
position = [0.0, 0.5, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 35
[integrator]
type = "path"
max_depth = 8
[[medium]]
type = "homogeneous"
shape = { type = "sphere", center = [0.0, 0.0, 0.0], radius = 0.8 }
sigma_a = 0.2
sigma_s = [1.5, 1.0, 0.5]
phase = { type = "hg", g = 0.3 }
[[light]]
type = "directional"
direction = [-1.0, -1.0, -0.5]
irradiance = 3
[[light]]
type = "environment"
radiance = [0.1, 0.15, 0.3]
"""

SCENE_DICT = {
    "name": "twin",
    "render": {"spp": 4, "seed": 7},
    "film": {"resolution": [24, 16]},
    "camera": {
        "type": "perspective",
        "position": np.array([0.0, 0.5, 4.0]),
        "look_at": (0.0, 0.0, 0.0),
        "fov": 35,
    },
    "integrator": {"type": "path", "max_depth": 8},
    "medium": [
        {
            "type": "homogeneous",
            "shape": {"type": "sphere", "center": [0.0, 0.0, 0.0], "radius": 0.8},
            "sigma_a": 0.2,
            "sigma_s": [1.5, 1.0, 0.5],
            "phase": {"type": "hg", "g": 0.3},
        }
    ],
    "light": [
        {"type": "directional", "direction": [-1.0, -1.0, -0.5], "irradiance": 3},
        {"type": "environment", "radiance": [0.1, 0.15, 0.3]},
    ],
}


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32).view(np.uint32)


def assert_same_image(a: brume.RenderResult, b: brume.RenderResult) -> None:
    for name in ("rgb", "alpha", "stderr"):
        assert np.array_equal(bits(getattr(a, name)), bits(getattr(b, name))), name
    assert a.spp == b.spp


def test_dict_scene_renders_the_same_image_as_the_toml_file(tmp_path: Path) -> None:
    f = tmp_path / "twin.toml"
    f.write_text(SCENE_TOML)
    from_file = brume.render(brume.load_file(f), threads=2)
    from_dict = brume.render(brume.load_dict(SCENE_DICT), threads=2)
    assert from_file.rgb.shape == (16, 24, 3) and from_file.rgb.dtype == np.float32
    assert from_file.rgb.max() > 0, "the test scene must not be black"
    assert_same_image(from_file, from_dict)
    # and a different seed gives a different image (the comparison can fail)
    other = brume.render(brume.load_dict(SCENE_DICT), seed=8, threads=2)
    assert not np.array_equal(bits(other.rgb), bits(from_dict.rgb))


def test_the_bundled_glow_scene_as_a_dict_renders_bit_identically() -> None:
    path = REPO / "scenes" / "glow.toml"
    d = tomllib.loads(path.read_text())
    a = brume.render(brume.load_file(path), spp=2, threads=2)
    b = brume.render(brume.load_dict(d, base_dir=path.parent), spp=2, threads=2)
    assert_same_image(a, b)


@pytest.mark.parametrize("path", sorted((REPO / "scenes").glob("*.toml")), ids=lambda p: p.name)
def test_every_bundled_scene_loads_the_same_way_from_a_dict(path: Path) -> None:
    d = tomllib.loads(path.read_text())
    a = brume.load_file(path)
    b = brume.load_dict(d, base_dir=path.parent)
    assert (a.resolution, a.spp, a.seed) == (b.resolution, b.spp, b.seed)


def key_of(d: dict) -> str:
    with pytest.raises(brume.SceneError) as e:
        brume.load_dict(d)
    assert e.value.key in str(e.value)
    assert e.value.line is None
    return e.value.key


def with_(path: str, value) -> dict:
    """SCENE_DICT with `path` (a.b[0].c) set to value."""
    import copy

    d = copy.deepcopy(SCENE_DICT)
    node = d
    parts = path.replace("]", "").replace("[", ".").split(".")
    for p in parts[:-1]:
        node = node[int(p)] if p.isdigit() else node[p]
    last = parts[-1]
    if last.isdigit():
        node[int(last)] = value
    else:
        node[last] = value
    return d


def test_bad_dicts_raise_scene_errors_naming_the_key() -> None:
    assert key_of(with_("camera.fovv", 3)) == "camera.fovv"
    assert key_of(with_("camera.fov", -3)) == "camera.fov"
    assert key_of(with_("medium[0].sigma_s", "blue")) == "medium[0].sigma_s"
    assert key_of(with_("medium[0].shape.radius", -1.0)).startswith("medium[0].shape")
    assert key_of(with_("film.resolution", [24.5, 16])).startswith("film.resolution")
    assert key_of(with_("light[1].type", "lamp")) == "light[1].type"
    assert key_of(with_("medium[0].phase", {"type": "hg", "g": object()})) == "medium[0].phase.g"
    assert key_of(with_("render.spp", 2**70)) == "render.spp"


def test_unknown_keys_suggest_the_nearest_one() -> None:
    with pytest.raises(brume.SceneError, match="did you mean `fov`"):
        brume.load_dict(with_("camera.fovv", 3))


def test_non_string_keys_and_non_dicts_are_refused() -> None:
    with pytest.raises(brume.SceneError) as e:
        brume.load_dict(with_("camera", {1: 2}))
    assert e.value.key == "camera"
    with pytest.raises(TypeError):
        brume.load_dict([1, 2])  # type: ignore[arg-type]


def test_a_bad_scene_file_names_its_line(tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(SCENE_TOML.replace("fov = 35", "fov = -3"))
    with pytest.raises(brume.SceneError) as e:
        brume.load_file(f)
    assert e.value.key == "camera.fov"
    assert e.value.line == SCENE_TOML.splitlines().index("fov = 35") + 1
    assert e.value.file == str(f)
    with pytest.raises(FileNotFoundError):
        brume.load_file(tmp_path / "missing.toml")


def test_pbrt_files_load() -> None:
    s = brume.load_file(REPO / "scenes" / "pbrt" / "fog_box.pbrt")
    assert s.resolution == (320, 200)
