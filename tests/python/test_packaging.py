"""The package as installed: where it was imported from, what the wheel ships (the abi3
extension, the stubs, py.typed), stubs that match the compiled module, docstrings everywhere."""

import ast
import inspect
import os
import sys
from pathlib import Path

import pytest

import funnelgen
import funnelgen._funnelgen as core

PACKAGE = Path(funnelgen.__file__).resolve().parent


@pytest.mark.skipif(os.environ.get("FUNNELGEN_TEST_INSTALLED") != "1", reason="only when testing the installed wheel")
def test_funnelgen_is_imported_from_the_installed_wheel():
    site = Path(sys.prefix).resolve()
    assert site in PACKAGE.parents, f"funnelgen imported from {PACKAGE}, not from the venv {site}"
    assert "site-packages" in PACKAGE.parts


def test_the_extension_is_abi3_and_the_stubs_ship_with_it():
    ext = Path(core.__file__).name
    assert ext.endswith(".abi3.so") or ext.endswith(".pyd"), ext
    assert (PACKAGE / "py.typed").is_file()
    assert (PACKAGE / "_funnelgen.pyi").is_file()


def stub_tree():
    return ast.parse((PACKAGE / "_funnelgen.pyi").read_text())


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_the_stubs_declare_exactly_what_the_compiled_module_has():
    tree = stub_tree()
    aliases = {"FloatArray", "BoolArray", "IntArray", "ArrayLike"}
    declared = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
            declared[node.name] = members
        elif isinstance(node, ast.FunctionDef):
            declared[node.name] = None
    assert public(declared) == public(dir(core))
    for name, members in declared.items():
        if members is None:
            continue
        cls = getattr(core, name)
        if issubclass(cls, BaseException):
            # Exceptions: every one is a FunnelError; the attributes their stubs declare are
            # set on each raised instance (test_planning.py checks them), not on the class.
            assert issubclass(cls, core.FunnelError), name
            continue
        have = public(dir(cls)) - public(dir(object))
        assert public(members) == have, f"{name}: stub {sorted(public(members) ^ have)} differ"
    assert aliases  # the aliases are typing helpers only


def test_every_public_name_has_a_docstring():
    missing = []
    for name in funnelgen.__all__:
        obj = getattr(funnelgen, name)
        if name == "__version__":
            continue
        if not (inspect.getdoc(obj) or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for m in public(dir(obj)) - public(dir(object)):
                if not (inspect.getdoc(getattr(obj, m)) or "").strip():
                    missing.append(f"{name}.{m}")
    for mod in ("funnelgen.batch", "funnelgen.plot"):
        module = __import__(mod, fromlist=["_"])
        for n in getattr(module, "__all__", []):
            if not (inspect.getdoc(getattr(module, n)) or "").strip():
                missing.append(f"{mod}.{n}")
    assert not missing, f"no docstring: {missing}"


def test_errors_are_value_errors():
    assert issubclass(funnelgen.FunnelError, ValueError)
    assert issubclass(funnelgen.NoPlanFound, funnelgen.FunnelError)
