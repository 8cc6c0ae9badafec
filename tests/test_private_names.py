"""A name that another module uses is public: no module of harness/, plant_fmu/ or controller_fmus/
imports an underscored name from another of the project's modules, or reads one through a module
it imported (`kpis._trapz`). An underscore then means what it says, that the owner may rename or
drop the name without looking elsewhere. Tests may still reach private names."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("harness", "plant_fmu", "controller_fmus")


def _module(root, path):
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules(root, packages=PACKAGES):
    return {_module(root, p): p for package in packages for p in (root / package).rglob("*.py")}


def _private(name):
    return name.startswith("_") and not name.startswith("__")   # dunders are Python's, not ours


def _source_module(own, is_package, node):
    """The absolute name of the module a `from ... import` reads from (relative imports resolved)."""
    if not node.level:
        return node.module or ""
    package = own.split(".") if is_package else own.split(".")[:-1]
    base = package[:len(package) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _dotted(node):
    """'a.b.c' of a Name or a chain of Attributes on a Name, else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    return ".".join([node.id] + parts[::-1])


def private_uses(path, modules, root=ROOT):
    """["module:line what"] for each underscored name of another project module that the file
    imports or reads as an attribute of an imported module."""
    own = _module(root, path)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    bound, out = {}, []   # local name -> the project module it stands for
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in PACKAGES:
                    local = alias.asname or alias.name.split(".")[0]
                    bound[local] = alias.name if alias.asname else local
        elif isinstance(node, ast.ImportFrom):
            src = _source_module(own, path.name == "__init__.py", node)
            if src.split(".")[0] not in PACKAGES:
                continue
            for alias in node.names:
                if "%s.%s" % (src, alias.name) in modules:
                    bound[alias.asname or alias.name] = "%s.%s" % (src, alias.name)
                elif _private(alias.name) and src != own:
                    out.append("%s:%d imports %s from %s" % (own, node.lineno, alias.name, src))
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Attribute) and _private(node.attr)):
            continue
        dotted = _dotted(node.value)
        if dotted is None:
            continue
        head, _, rest = dotted.partition(".")
        if head not in bound:
            continue
        target = bound[head] + ("." + rest if rest else "")
        if target in modules and target != own:
            out.append("%s:%d uses %s.%s" % (own, node.lineno, target, node.attr))
    return out


def test_no_module_uses_another_modules_private_names():
    modules = _modules(ROOT)
    bad = [use for path in sorted(modules.values()) for use in private_uses(path, modules)]
    assert not bad, "\n".join(bad)


def test_the_check_sees_each_way_of_reaching_a_private_name(tmp_path):
    # the rule above passes vacuously if the checker is blind; a small package shows it is not
    pkg = tmp_path / "harness"
    (pkg / "sub").mkdir(parents=True)
    for rel in ("__init__.py", "sub/__init__.py", "sub/owner.py"):
        (pkg / rel).write_text("def _hidden():\n    pass\n\n\ndef shown():\n    _hidden()\n")
    (pkg / "user.py").write_text(
        "import harness.sub.owner\n"
        "import harness.sub.owner as own\n"
        "from . import sub\n"
        "from .sub import owner\n"
        "from .sub.owner import _hidden, shown\n"
        "from .sub import _hidden as h\n"
        "own._hidden(); owner._hidden(); sub.owner._hidden(); harness.sub.owner._hidden()\n"
        "own.shown(); owner.__name__; self_like = object(); self_like._x\n")
    modules = _modules(tmp_path, ("harness",))
    found = private_uses(pkg / "user.py", modules, tmp_path)
    assert found == ["harness.user:5 imports _hidden from harness.sub.owner",
                     "harness.user:6 imports _hidden from harness.sub"] + \
        ["harness.user:7 uses harness.sub.owner._hidden"] * 4, found
    assert private_uses(pkg / "sub" / "owner.py", modules, tmp_path) == []
