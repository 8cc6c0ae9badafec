"""The layout tells the architecture: harness/ grouped by role, imports running downward only,
no import circle, and the FMU runtime code free of the harness, numpy and scipy."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HARNESS = ROOT / "harness"
# what each group may import from the harness besides itself
# (cosim: the co-simulation engine, arm- and study-agnostic; fmus: building and locating the
# project's FMUs, which needs the engine's choices but no scenario; core: the study's scenarios,
# one run and its KPIs)
ALLOWED = {
    "cosim": set(),
    "fmus": {"cosim"},
    "core": {"cosim", "fmus"},
    "studies": {"core", "cosim", "fmus"},
    "interop": {"core", "cosim", "fmus"},
    "report": {"core", "studies", "cosim"},
    "top": {"core", "studies", "interop", "report", "cosim", "fmus"},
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
    assert groups == {"cosim", "fmus", "core", "studies", "report", "interop"} | TOP_PACKAGES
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


# What tells one arm from another: the arms' names, their [plant] keys, and the columns and KPI names
# only one arm has. Only harness/core/arms.py (the arms' one description) may test a value against them.
ARM_MARKERS = {"ur5", "planar", "spatial", "model", "links", "z", "qw", "qw_ref", "z_ref", "theta3", "joint1_x",
               "int_avg_error", "rms_angle_after_transient"}
ARMS_HOME = HARNESS / "core" / "arms.py"


def _arm_tests(path):
    """(line, text) of the places in a file that compare a value with an arm marker, or look up a marker
    key of a scenario's [plant] to compare it."""
    tree = ast.parse(path.read_text())
    out = []

    def marker(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in ARM_MARKERS:
            return True
        # plant.get("model"), plant["links"], ...: a marker key read to be compared
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get":
            return bool(node.args) and marker(node.args[0])
        if isinstance(node, ast.Subscript):
            return marker(node.slice)
        return False

    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left] + node.comparators
            if any(marker(o) for o in operands) and any(isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn))
                                                         for op in node.ops):
                out.append((node.lineno, ast.unparse(node)))
    return out


def test_one_place_tells_which_arm_a_run_is():
    bad = []
    for path in sorted(HARNESS.rglob("*.py")):
        if path == ARMS_HOME:
            continue
        bad += ["%s:%d: %s" % (path.relative_to(ROOT), line, text) for line, text in _arm_tests(path)]
    assert not bad, "tests for an arm outside harness/core/arms.py (ask its description instead):\n" + "\n".join(bad)


def test_the_arm_test_finds_what_it_is_for(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text('def f(sc, table, k):\n'
                     '    a = sc["plant"].get("model") == "ur5"\n'
                     '    b = "qw_ref" in table\n'
                     '    c = "int_avg_error" not in k\n'
                     '    d = sc["plant"]["links"] == 3\n'
                     '    e = "x" in table\n')
    assert [line for line, _ in _arm_tests(probe)] == [2, 3, 4, 5]
    assert _arm_tests(ARMS_HOME), "the arms' description tests the arm: the test sees it"


def test_the_fmu_runtime_knows_no_arm():
    # fmu_runtime is the glue under every FMU; the arm models build on it, never the reverse
    for path in (ROOT / "fmu_runtime").rglob("*.py"):
        for imp in _imports(path):
            assert imp.split(".")[0] not in ("plant_fmu", "controller_fmus"), (path, imp)
