"""Print the project's longest modules and longest functions (lines), for the house's size rule.

    python .ci/sizes.py [ROOT] [--top N]

Modules: every .py file under fmu_runtime/, plant_fmu/, controller_fmus/, harness/ and
tests/, by physical lines. Functions: every def (methods and nested defs
included) by the lines from its `def` (decorators included) to its last line.
"""

import ast
import sys
from pathlib import Path

PACKAGES = ("fmu_runtime", "plant_fmu", "controller_fmus", "harness", "tests")


def modules(root):
    """[(lines, relative path)] of every Python module of the project."""
    out = []
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            out.append((len(path.read_text(encoding="utf-8").splitlines()), path.relative_to(root).as_posix()))
    return out


def functions(root):
    """[(lines, "path:qualified.name")] of every function of the project."""
    out = []
    for _, rel in modules(root):
        tree = ast.parse((root / rel).read_text(encoding="utf-8"))

        def walk(node, prefix):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    first = min([child.lineno] + [d.lineno for d in child.decorator_list])
                    out.append((child.end_lineno - first + 1, f"{rel}:{prefix}{child.name}"))
                    walk(child, f"{prefix}{child.name}.")
                elif isinstance(child, ast.ClassDef):
                    walk(child, f"{prefix}{child.name}.")

        walk(tree, "")
    return out


def main(argv):
    top = 15
    if "--top" in argv:
        i = argv.index("--top")
        top = int(argv[i + 1])
        del argv[i:i + 2]
    root = Path(argv[0]) if argv else Path(__file__).resolve().parent.parent
    for title, rows in (("modules", modules(root)), ("functions", functions(root))):
        print(f"longest {top} {title}:")
        for lines, name in sorted(rows, key=lambda r: (-r[0], r[1]))[:top]:
            print(f"  {lines:5d}  {name}")


if __name__ == "__main__":
    main(sys.argv[1:])
