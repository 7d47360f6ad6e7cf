"""The type hints and docstrings ship with the package and match the native module."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import brume
from brume import _brume


def stub() -> ast.Module:
    p = Path(_brume.__file__).with_name("_brume.pyi")
    assert p.exists(), f"{p} is not installed"
    return ast.parse(p.read_text())


def stub_names(tree: ast.Module) -> dict[str, set[str]]:
    """Top-level names of the stub, and per class the names of its members."""
    out: dict[str, set[str]] = {"": set()}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[""].add(node.name)
        if isinstance(node, ast.ClassDef):
            out[node.name] = {
                n.name if isinstance(n, ast.FunctionDef) else n.target.id  # type: ignore[union-attr]
                for n in node.body
                if isinstance(n, ast.FunctionDef)
                or (isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name))
            }
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[""].add(node.target.id)
    return out


def test_the_native_stub_covers_the_native_module() -> None:
    names = stub_names(stub())
    public = {n for n in dir(_brume) if not n.startswith("_")} | {"__version__"}
    assert public - names[""] == set(), "native names without a type hint"
    assert names[""] - public - {"_Array", "_Matrix", "_BBox"} == set(), "hints for names that do not exist"
    for cls in ("Scene", "RenderOutput", "VdbFile", "VdbGrid", "Volume"):
        members = {n for n in dir(getattr(_brume, cls)) if not n.startswith("_")}
        assert members - names[cls] == set(), cls
        assert names[cls] - members == set(), cls


def test_the_package_is_typed_and_documented() -> None:
    pkg = Path(brume.__file__).parent
    assert (pkg / "py.typed").exists()
    for mod in (brume, brume.vdb, brume.nrrd, brume.raw):
        assert mod.__doc__, mod.__name__
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                assert inspect.getdoc(obj), f"{mod.__name__}.{name} has no docstring"
                if inspect.isfunction(obj):
                    sig = inspect.signature(obj)
                    assert sig.return_annotation is not inspect.Signature.empty, f"{name}: no return type"


def test_exceptions_are_named_as_users_import_them() -> None:
    for e in (brume.BrumeError, brume.SceneError, brume.FormatError):
        assert e.__module__ == "brume" and issubclass(e, Exception)
    assert issubclass(brume.SceneError, brume.BrumeError) and issubclass(brume.FormatError, brume.BrumeError)
