"""brume.vdb against `brume probe`/`brume info` and against OpenVDB itself."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import brume
from conftest import REPO, run_cli, shared_vdb_files

REPO_VDB = REPO / "tests" / "data" / "vdb"
SYSTEM_PYTHON = Path("/usr/bin/python3")


def floats(text: str) -> np.ndarray:
    rows = []
    for line in text.splitlines():
        rows.append([1.0 if t == "true" else 0.0 if t == "false" else float(t) for t in line.split()])
    return np.array(rows, dtype=np.float64)


def grids_of(path: Path):
    """The grids of `path` that hold anything (empty grids have no bounding box)."""
    f = brume.vdb.open(path)
    for name in f.grids:
        g = f[name]
        if g.index_bbox is not None:
            yield f, g


def random_ijk(g, n: int, seed: int) -> np.ndarray:
    lo, hi = (np.array(b) for b in g.index_bbox)
    rng = np.random.default_rng(seed)
    inside = rng.integers(lo, hi + 1, size=(n, 3))
    outside = np.array([lo - 1, hi + 1, lo - 100, [lo[0], hi[1] + 3, lo[2]]])
    return np.concatenate([inside, outside]).astype(np.int32)


def test_to_numpy_equals_brume_probe_on_the_real_files(real_vdbs, brume_cli) -> None:
    checked = 0
    for path in real_vdbs:
        for _, g in grids_of(path):
            values, m = g.to_numpy()
            lo = np.array(g.index_bbox[0])
            ijk = random_ijk(g, 3000, seed=len(g.name))
            text = "\n".join(" ".join(map(str, p)) for p in ijk)
            expected = floats(run_cli(brume_cli, "probe", str(path), "--grid", g.name, stdin=text))
            inside = np.all((ijk >= lo) & (ijk < lo + values.shape[:3]), axis=1)
            idx = ijk[inside] - lo
            got = values[idx[:, 0], idx[:, 1], idx[:, 2]].astype(np.float64).reshape(len(idx), -1)
            assert np.array_equal(got, expected[inside].reshape(len(idx), -1), equal_nan=True), (path, g.name)
            # probe() outside the box as well
            p = np.asarray(g.probe(ijk), dtype=np.float64).reshape(len(ijk), -1)
            assert np.array_equal(p, expected.reshape(len(ijk), -1), equal_nan=True)
            # the transform maps array index 0 to the bbox corner
            assert np.allclose(m @ np.array([0, 0, 0, 1.0]), g.index_to_world @ np.append(lo, 1.0))
            checked += 1
    assert checked > 0


def test_metadata_is_what_brume_info_says(real_vdbs, brume_cli) -> None:
    for path in real_vdbs:
        f = brume.vdb.open(path)
        expected = json.loads(run_cli(brume_cli, "info", str(path), "--json"))
        assert f.info == expected
        assert [g["name"] for g in f.grid_info()] == f.grids
        g = f[f.grids[0]]
        entry = f.grid_info()[0]
        assert g.active_voxel_count == entry["active_voxels"] and g.leaf_count == entry["leaves"]
        assert list(map(list, g.index_bbox)) == entry["index_bbox"]


def test_sample_equals_brume_probe_world(real_vdbs, brume_cli) -> None:
    for path in real_vdbs:
        for _, g in grids_of(path):
            lo, hi = (np.array(b, dtype=np.float64) for b in g.index_bbox)
            rng = np.random.default_rng(1)
            idx = rng.uniform(lo - 2, hi + 2, size=(500, 3))
            world = (g.index_to_world @ np.c_[idx, np.ones(len(idx))].T).T[:, :3]
            text = "\n".join(" ".join(repr(float(x)) for x in p) for p in world)
            expected = floats(run_cli(brume_cli, "probe", str(path), "--grid", g.name, "--world", stdin=text))
            # the CLI prints float32 values in their shortest form: compare as float32
            got = np.asarray(g.sample(world)).reshape(expected.shape)
            assert got.dtype == np.float32
            assert np.array_equal(got, expected.astype(np.float32), equal_nan=True), (path, g.name)


def test_to_numpy_equals_the_values_openvdb_recorded(real_vdbs) -> None:
    """The .json files beside the real files were written with OpenVDB's Python binding."""
    checked = 0
    for path in real_vdbs:
        js = path.with_suffix(".json")
        if not js.exists():
            continue
        f = brume.vdb.open(path)
        for rec in json.loads(js.read_text())["grids"]:
            g = f[rec["name"]]
            for s in rec.get("samples", []):
                v = g.probe(s["ijk"])
                assert np.allclose(np.asarray(v, dtype=np.float64), np.asarray(s["value"], dtype=np.float64), rtol=0, atol=0), s
                assert bool(g.probe_active(s["ijk"])) == s["active"]
                checked += 1
    if checked == 0:
        pytest.skip("no OpenVDB sample records (.json) beside the real files")


def openvdb_python() -> Path | None:
    if not SYSTEM_PYTHON.exists():
        return None
    r = subprocess.run(
        [str(SYSTEM_PYTHON), "-c", "import numpy\ntry:\n import pyopenvdb\nexcept ImportError:\n import openvdb"],
        capture_output=True,
    )
    return SYSTEM_PYTHON if r.returncode == 0 else None


def test_to_numpy_equals_openvdb_dense_values(tmp_path: Path) -> None:
    """OpenVDB's own binding (Debian's python3-openvdb imports only under /usr/bin/python3, so
    a helper script runs there and hands the arrays over as .npy files)."""
    py = openvdb_python()
    if py is None:
        pytest.skip("OpenVDB's Python binding is not installed for /usr/bin/python3 (apt install python3-openvdb)")
    files = shared_vdb_files() + sorted(REPO_VDB.glob("*.vdb"))
    checked = 0
    unsupported: list[str] = []
    for path in files:
        if path.stat().st_size > 4 << 20:
            continue
        try:
            grids = list(grids_of(path))
        except brume.FormatError as e:
            # brume refuses some files on purpose (frustum maps are not affine)
            assert "unsupported" in str(e), e
            unsupported.append(f"{path.name} (brume: unsupported)")
            continue
        for _, g in grids:
            if g.index_bbox is None:
                continue
            lo, hi = (np.array(b) for b in g.index_bbox)
            if np.prod(hi - lo + 1) > 8 << 20:
                continue  # too large to hold densely (the 8192×4096×4096 tile test files)
            out = tmp_path / "v.npy"
            r = subprocess.run(
                [str(py), str(Path(__file__).with_name("openvdb_dump.py")), str(path), g.name, str(out)],
                capture_output=True, text=True,
            )
            if r.returncode == 3:
                unsupported.append(f"{path.name}:{g.name} ({r.stdout.strip()})")
                continue
            if r.returncode != 0:
                pytest.fail(f"OpenVDB could not read {path.name}:{g.name}: {r.stderr[-500:]}")
            meta = json.loads(r.stdout)
            values, _ = g.to_numpy()
            assert meta["bbox"] == [list(map(int, lo)), list(map(int, hi))], (path, g.name)
            theirs = np.load(out)
            ours = values.astype(theirs.dtype) if values.dtype == np.bool_ else values
            assert ours.shape == theirs.shape, (path, g.name)
            assert np.array_equal(ours.astype(np.float64), theirs.astype(np.float64), equal_nan=True), (path, g.name)
            checked += 1
    assert checked > 0
    print(f"compared with OpenVDB: {checked} grids")
    if unsupported:
        print(f"OpenVDB's binding cannot read (not compared): {', '.join(unsupported)}")


def test_leaves_hold_the_probed_values() -> None:
    path = REPO_VDB / "modes_float_zip.vdb"
    for _, g in grids_of(path):
        leaves = g.leaves()
        assert len(leaves.origins) == g.leaf_count
        assert leaves.values.shape == (g.leaf_count, 8, 8, 8)
        assert (leaves.origins % 8 == 0).all()
        for o, block, act in zip(leaves.origins, leaves.values, leaves.active):
            ijk = o + np.argwhere(np.ones((8, 8, 8), bool))
            assert np.array_equal(g.probe(ijk), block.reshape(-1))
            assert np.array_equal(g.probe_active(ijk), act.reshape(-1))


def test_a_malformed_vdb_raises_and_never_crashes(tmp_path: Path) -> None:
    src = (REPO_VDB / "modes_float_zip.vdb").read_bytes()
    rng = np.random.default_rng(5)
    cases = [b"", b"garbage", src[:8], src[: len(src) // 2], src[:-1]]
    for _ in range(40):
        b = bytearray(src)
        for pos in rng.integers(0, len(b), size=4):
            b[pos] = int(rng.integers(0, 256))
        cases.append(bytes(b))
    raised = 0
    for i, data in enumerate(cases):
        p = tmp_path / f"bad{i}.vdb"
        p.write_bytes(data)
        try:
            f = brume.vdb.open(p)
            for name in f.grids:
                g = f[name]
                g.leaves()
                if g.index_bbox is not None and np.prod(np.array(g.index_bbox[1]) - g.index_bbox[0] + 1) < 1 << 24:
                    g.to_numpy()
        except brume.BrumeError as e:
            assert str(p) in str(e) or "grid" in str(e), e
            raised += 1
    assert raised >= 5  # at least the truncated ones


def test_missing_files_raise_file_not_found(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        brume.vdb.open(tmp_path / "nope.vdb")
    with pytest.raises(KeyError):
        brume.vdb.open(REPO_VDB / "modes_float_zip.vdb")["nope"]


def test_nrrd_files_load(tmp_path: Path) -> None:
    a = (np.arange(4 * 3 * 2, dtype=np.float32) + 1).reshape(4, 3, 2)
    hdr = (
        "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 3 2\nencoding: raw\nendian: little\n"
        "space directions: (0.5,0,0) (0,0.5,0) (0,0,2)\nspace origin: (1,2,3)\n\n"
    )
    p = tmp_path / "a.nrrd"
    p.write_bytes(hdr.encode() + np.asfortranarray(a).tobytes(order="F"))
    v = brume.nrrd.open(p)
    values, m = v.to_numpy()
    assert np.array_equal(values[:4, :3, :2], a)
    assert v.probe([3, 2, 1]) == a[3, 2, 1]
    assert np.allclose(v.index_to_world @ [1, 1, 1, 1], [1.5, 2.5, 5, 1])
