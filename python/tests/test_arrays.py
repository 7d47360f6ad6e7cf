"""numpy arrays as grid sources: the same grid as a raw file of the same samples."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import brume

SHAPE = (24, 16, 20)  # [i, j, k]: x, y, z


def blob() -> np.ndarray:
    i, j, k = np.meshgrid(*[np.linspace(-1, 1, n) for n in SHAPE], indexing="ij")
    # Not symmetric in any axis, so a transposed layout cannot pass.
    return np.clip(1.0 - (i - 0.2) ** 2 - 2 * (j + 0.1) ** 2 - 1.5 * k**2 + 0.3 * i * k, 0, None).astype(
        np.float32
    )


ORIGIN = [-1.2, -0.8, -1.0]
SPACING = [0.1, 0.1, 0.1]


def scene(grid_source: dict) -> dict:
    return {
        "render": {"spp": 4, "seed": 3},
        "film": {"resolution": [20, 14]},
        "camera": {"type": "perspective", "position": [0.4, 0.6, 4.0], "look_at": [0, 0, 0], "fov": 40},
        "integrator": {"type": "path", "max_depth": 6},
        "grids": {"density": grid_source},
        "medium": [{"type": "grid", "density": "density", "sigma_a": 0.5, "sigma_s": 3.0}],
        "light": [{"type": "directional", "direction": [-1, -1, -1], "irradiance": 4}],
    }


def raw_source(tmp_path: Path, a: np.ndarray) -> dict:
    f = tmp_path / "blob.raw"
    # raw scans are x fastest: Fortran order of a[i, j, k]
    f.write_bytes(np.asfortranarray(a).tobytes(order="F"))
    return {"type": "raw", "file": str(f), "dims": list(a.shape), "kind": "f32", "origin": ORIGIN, "spacing": SPACING}


def test_an_array_grid_renders_like_the_same_samples_in_a_raw_file(tmp_path: Path) -> None:
    a = blob()
    arr = brume.render(brume.load_dict(scene({"type": "array", "data": a, "origin": ORIGIN, "spacing": SPACING})))
    raw = brume.render(brume.load_dict(scene(raw_source(tmp_path, a))))
    assert arr.alpha.max() > 0.05, "the medium must be visible"
    assert np.array_equal(arr.rgb.view(np.uint32), raw.rgb.view(np.uint32))
    assert np.array_equal(arr.alpha.view(np.uint32), raw.alpha.view(np.uint32))
    # the layout matters: the transposed array gives another image
    t = np.ascontiguousarray(np.transpose(a, (0, 2, 1)))
    other = brume.render(brume.load_dict(scene({"type": "array", "data": t, "origin": ORIGIN, "spacing": SPACING})))
    assert not np.array_equal(other.rgb, raw.rgb)


def test_arrays_round_trip_through_a_raw_file(tmp_path: Path) -> None:
    a = blob()
    src = raw_source(tmp_path, a)
    v = brume.raw.open(src["file"], a.shape, "f32", origin=ORIGIN, spacing=SPACING)
    values, m = v.to_numpy()
    lo = v.index_bbox[0]
    # brume's bounding box is whole 8³ bricks: the array sits inside it, zeros around it
    got = values[-lo[0] : -lo[0] + a.shape[0], -lo[1] : -lo[1] + a.shape[1], -lo[2] : -lo[2] + a.shape[2]]
    assert np.array_equal(got, a)
    assert values.sum() == pytest.approx(float(a.sum(dtype=np.float64)), rel=1e-6)
    # the transform maps array index → world
    idx = np.array([3, 5, 7])
    world = (m @ np.append(idx, 1.0))[:3]
    assert np.allclose(world, np.array(ORIGIN) + np.array(SPACING) * (idx + np.array(lo)))
    # probe and sample agree with the array
    assert v.probe([2, 3, 4]) == a[2, 3, 4]
    p = np.array(ORIGIN) + np.array(SPACING) * np.array([2, 3, 4])
    assert v.sample(p) == pytest.approx(float(a[2, 3, 4]), abs=1e-6)
    # leaves cover the non-zero samples
    leaves = v.leaves()
    assert leaves.values.shape[1:] == (8, 8, 8)
    assert leaves.values.sum(dtype=np.float64) == pytest.approx(float(a.sum(dtype=np.float64)), rel=1e-6)


def test_array_dtypes_are_converted_and_shapes_checked() -> None:
    a = blob().astype(np.float64)
    brume.load_dict(scene({"type": "array", "data": a, "origin": ORIGIN, "spacing": SPACING}))
    with pytest.raises(brume.SceneError) as e:
        brume.load_dict(scene({"type": "array", "data": np.zeros((4, 4)), "origin": ORIGIN}))
    assert e.value.key == "grids.density.data"
    with pytest.raises(brume.SceneError) as e:
        brume.load_dict(scene({"type": "array", "data": a, "spacing": [0.1, -1, 0.1]}))
    assert e.value.key == "grids.density"
    with pytest.raises(brume.SceneError) as e:
        brume.load_dict(scene({"type": "array", "data": "nothing"}))
    assert e.value.key == "grids.density.data"
    neg = blob()
    neg[3, 3, 3] = -1
    with pytest.raises(brume.BrumeError, match="density"):
        brume.load_dict(scene({"type": "array", "data": neg}))
    assert brume.load_dict(scene({"type": "array", "data": neg, "sanitize": True}))


def test_a_toml_file_cannot_name_an_array_it_was_not_given(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    f.write_text(
        """
[camera]
type = "perspective"
position = [0, 0, 4]
look_at = [0, 0, 0]
[grids.density]
type = "array"
data = "mine"
[[medium]]
type = "grid"
density = "density"
"""
    )
    with pytest.raises(brume.SceneError) as e:
        brume.load_file(f)
    assert e.value.key == "grids.density.data"
    assert e.value.line == 8
    assert "mine" in str(e.value)


def test_numpy_arrays_round_trip_through_the_grid_the_renderer_builds() -> None:
    """numpy → the array source's brume grid (the code load_dict uses) → numpy, exactly."""
    a = blob()
    a[0, 0, 0] = 7.5  # a corner sample: the array's origin lands where it should
    v = brume.from_numpy(a, origin=ORIGIN, spacing=SPACING)
    values, m = v.to_numpy()
    lo = np.array(v.index_bbox[0])
    assert (lo <= 0).all() and (lo % 8 == 0).all()
    inner = values[-lo[0] : -lo[0] + SHAPE[0], -lo[1] : -lo[1] + SHAPE[1], -lo[2] : -lo[2] + SHAPE[2]]
    assert inner.dtype == np.float32 and np.array_equal(inner.view(np.uint32), a.view(np.uint32))
    assert values.sum(dtype=np.float64) == pytest.approx(a.sum(dtype=np.float64), rel=1e-12)
    # index → world: array index (i, j, k) of the dense block is sample lo + (i, j, k)
    ijk = np.array([[0, 0, 0], [5, 3, 9], [23, 15, 19]])
    world = (m @ np.c_[ijk - lo, np.ones(3)].T).T[:, :3]
    assert np.allclose(world, np.array(ORIGIN) + np.array(SPACING) * ijk)
    assert np.array_equal(v.probe(ijk), a[tuple(ijk.T)])
    # trilinear sampling at the sample positions gives the samples; between them, the mean
    assert np.allclose(v.sample(np.array(ORIGIN) + np.array(SPACING) * ijk), a[tuple(ijk.T)], rtol=1e-6, atol=1e-6)
    mid = np.array(ORIGIN) + np.array(SPACING) * (np.array([5, 3, 9]) + 0.5)
    assert v.sample(mid) == pytest.approx(float(a[5:7, 3:5, 9:11].mean(dtype=np.float64)), rel=1e-5)
    # half-float storage rounds each sample to float16, as the renderer would hold it
    h = brume.from_numpy(a, origin=ORIGIN, spacing=SPACING, storage="f16")
    hv, _ = h.to_numpy()
    hinner = hv[-lo[0] : -lo[0] + SHAPE[0], -lo[1] : -lo[1] + SHAPE[1], -lo[2] : -lo[2] + SHAPE[2]]
    assert np.array_equal(hinner, a.astype(np.float16).astype(np.float32))
    with pytest.raises(ValueError):
        brume.from_numpy(np.zeros((3, 3)))
    with pytest.raises(ValueError):
        brume.from_numpy(a, storage="f8")
    with pytest.raises(brume.BrumeError):
        brume.from_numpy(a, spacing=[0.1, 0.0, 0.1])
