"""The type stub names every public name of the package and every public method and
attribute of its classes, each with a docstring."""

import ast
import pathlib

import parafault

STUB = pathlib.Path(parafault.__file__).with_name("__init__.pyi")


def stub_tree():
    return ast.parse(STUB.read_text())


def test_every_public_name_in_stub():
    tree = stub_tree()
    top = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    assert set(parafault.__all__) - {"__version__"} <= top
    assert (STUB.parent / "py.typed").exists()


def test_every_method_in_stub_with_docstring():
    tree = stub_tree()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            assert ast.get_docstring(node), node.name
        if not isinstance(node, ast.ClassDef):
            continue
        assert ast.get_docstring(node), node.name
        cls = getattr(parafault, node.name)
        in_stub = {
            n.name for n in node.body if isinstance(n, ast.FunctionDef)
        } | {
            n.target.id for n in node.body if isinstance(n, ast.AnnAssign)
        }
        public = {a for a in dir(cls) if not a.startswith("_")}
        if issubclass(cls, BaseException):
            continue
        assert public <= in_stub, (node.name, public - in_stub)
        for n in node.body:
            if isinstance(n, ast.FunctionDef) and not n.name.startswith("_"):
                assert ast.get_docstring(n), (node.name, n.name)
