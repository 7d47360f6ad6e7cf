"""Shared fixtures: the repository root, the `brume` CLI, the real VDB files."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SHARED_VDB = REPO.parent / "shared" / "data" / "vdb"


def cli_path() -> Path | None:
    """The brume CLI: $BRUME_BIN, else the release build of this checkout."""
    env = os.environ.get("BRUME_BIN")
    if env:
        return Path(env)
    p = REPO / "target" / "release" / "brume"
    return p if p.exists() else (Path(shutil.which("brume")) if shutil.which("brume") else None)


@pytest.fixture(scope="session")
def brume_cli() -> Path:
    p = cli_path()
    if p is None:
        pytest.skip("no brume CLI: run `cargo build --release` first or set BRUME_BIN")
    return p


def run_cli(cli: Path, *args: str, stdin: str | None = None) -> str:
    r = subprocess.run(
        [str(cli), *args], input=stdin, capture_output=True, text=True, check=False
    )
    assert r.returncode == 0, f"brume {' '.join(args)} failed: {r.stderr}"
    return r.stdout


def shared_vdb_files() -> list[Path]:
    return sorted(SHARED_VDB.glob("*.vdb")) if SHARED_VDB.is_dir() else []


@pytest.fixture(scope="session")
def real_vdbs() -> list[Path]:
    files = shared_vdb_files()
    if not files:
        pytest.skip(f"no real VDB files in {SHARED_VDB} (the shared data folder beside the repository)")
    return files
