"""The package surface: every binding has a docstring and an entry in the .pyi stub, and vice versa."""

import ast
import pathlib

import voxfuse
from voxfuse import _voxfuse


def stub_names():
    stub = pathlib.Path(voxfuse.__file__).with_name("__init__.pyi")
    tree = ast.parse(stub.read_text())
    names, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} | {
                n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
    return names, members


def public(obj):
    return {n for n in dir(obj) if not n.startswith("_")}


def test_stub_lists_every_binding():
    names, members = stub_names()
    bound = public(_voxfuse)
    python_helpers = {"elevation_map_from_points", "elevation_map_from_las"}
    assert bound <= names, f"missing from __init__.pyi: {sorted(bound - names)}"
    assert names - bound <= python_helpers, f"stubbed but not bound: {sorted(names - bound - python_helpers)}"
    for cls in (c for c in bound if isinstance(getattr(_voxfuse, c), type) and c != "Error"):
        missing = public(getattr(_voxfuse, cls)) - members.get(cls, set())
        assert not missing, f"{cls}: missing from the stub: {sorted(missing)}"


def test_every_function_has_a_docstring():
    for name in public(_voxfuse):
        obj = getattr(_voxfuse, name)
        if callable(obj) and not isinstance(obj, type):
            doc = obj.__doc__ or ""
            assert len(doc.split("\n", 1)[-1].strip()) > 10, f"{name} has no docstring"
