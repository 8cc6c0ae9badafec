"""The layout tells the architecture: harness/ grouped by role, imports running downward only,
no import circle, and the FMU runtime code free of the harness, numpy and scipy."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HARNESS = ROOT / "harness"
# what each group may import from the harness besides itself
ALLOWED = {
    "core": set(),
    "studies": {"core"},
    "interop": {"core"},
    "report": {"core", "studies"},
    "top": {"core", "studies", "interop", "report"},
}
# packages of the top level: like the command line and the API they use every group (the
# benchmarks time the API's campaign run), and no group uses them
TOP_PACKAGES = {"bench"}


def _module(path):
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path):
    """The absolute names of the modules a file imports (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    own = _module(path).split(".")
    package = own if path.name == "__init__.py" else own[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out.add(mod)
            out.update("%s.%s" % (mod, alias.name) for alias in node.names)  # `from . import x`
    return out


def _group(module):
    parts = module.split(".")
    return parts[1] if len(parts) >= 2 and parts[1] in ALLOWED else "top"


def _harness_modules():
    return {_module(p): p for p in HARNESS.rglob("*.py")}


def test_harness_is_grouped_by_role():
    groups = {p.name for p in HARNESS.iterdir() if p.is_dir() and (p / "__init__.py").is_file()}
    assert groups == {"core", "studies", "report", "interop"} | TOP_PACKAGES
    top = sorted(p.name for p in HARNESS.glob("*.py"))
    assert len(top) <= 8, top  # the command line and the API; the rest lives in its group


def test_imports_run_downward():
    modules = _harness_modules()
    bad = []
    for name, path in modules.items():
        mine = _group(name)
        for imp in _imports(path):
            if not imp.startswith("harness.") or imp not in modules:
                continue
            theirs = _group(imp)
            if theirs != mine and theirs not in ALLOWED[mine]:
                bad.append("%s (%s) imports %s (%s)" % (name, mine, imp, theirs))
    assert not bad, "\n".join(bad)


def test_no_import_circle():
    modules = _harness_modules()
    graph = {name: {i for i in _imports(p) if i in modules and i != name and not i == "harness"}
             for name, p in modules.items()}
    graph = {k: {i for i in v if not modules[i].name == "__init__.py"} for k, v in graph.items()}
    state = {}

    def visit(node, stack):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                raise AssertionError("import circle: %s" % " -> ".join(stack + [node, nxt]))
            if nxt not in state:
                visit(nxt, stack + [node])
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [])


def test_fmu_runtime_code_is_plain_python():
    for folder in ("fmu_runtime", "plant_fmu", "controller_fmus"):
        for path in (ROOT / folder).rglob("*.py"):
            for imp in _imports(path):
                top = imp.split(".")[0]
                assert top not in ("harness", "numpy", "scipy", "fmpy"), (path, imp)


def test_the_fmu_runtime_knows_no_arm():
    # fmu_runtime is the glue under every FMU; the arm models build on it, never the reverse
    for path in (ROOT / "fmu_runtime").rglob("*.py"):
        for imp in _imports(path):
            assert imp.split(".")[0] not in ("plant_fmu", "controller_fmus"), (path, imp)
