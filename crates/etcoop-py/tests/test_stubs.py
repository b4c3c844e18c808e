"""The typed stubs (_etcoop.pyi) describe the compiled module: the same public functions,
classes and class members, in both directions (a renamed or added binding fails here)."""
from __future__ import annotations

import ast
from pathlib import Path

import etcoop
from etcoop import _etcoop

STUB = Path(etcoop.__file__).with_name("_etcoop.pyi")
PROTOCOLS = {"ControllerLike", "TriggerLike"}  # documentation-only protocols (no runtime object)


def _stub_tree():
    tree = ast.parse(STUB.read_text())
    funcs, classes, names = set(), {}, set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            funcs.add(node.name)
        elif isinstance(node, ast.ClassDef):
            members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
            members |= {n.target.id for n in node.body
                        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)}
            classes[node.name] = members
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return funcs, classes, names


def test_the_stub_file_is_installed_with_the_marker():
    assert STUB.is_file()
    assert STUB.with_name("py.typed").is_file()


def test_stub_functions_and_classes_match_the_module():
    funcs, classes, names = _stub_tree()
    public = {n for n in dir(_etcoop) if not n.startswith("_")}
    runtime_funcs = {n for n in public if callable(getattr(_etcoop, n))
                     and not isinstance(getattr(_etcoop, n), type)}
    runtime_classes = {n for n in public if isinstance(getattr(_etcoop, n), type)}
    stub_public_funcs = {f for f in funcs if not f.startswith("_")}
    assert stub_public_funcs == runtime_funcs
    assert set(classes) - PROTOCOLS == runtime_classes
    # private functions the package's Python layer calls must be stubbed and exist
    for f in funcs - stub_public_funcs:
        assert callable(getattr(_etcoop, f)), f
    for n in names:
        assert hasattr(_etcoop, n), n


def test_stub_class_members_match_the_module():
    _, classes, _ = _stub_tree()
    for cls, members in classes.items():
        if cls in PROTOCOLS:
            continue
        obj = getattr(_etcoop, cls)
        runtime = {m for m in vars(obj) if not m.startswith("_")}
        stubbed = {m for m in members if not m.startswith("_")}
        assert stubbed == runtime, (cls, sorted(stubbed ^ runtime))
        for m in members:  # dunders and private helpers in the stub exist too
            assert hasattr(obj, m), (cls, m)
