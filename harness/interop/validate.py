"""FMPy's validation of every built FMU, FMI 2.0 and 3.0, and the FMUs stepped by a plain C host."""

from pathlib import Path

from ..fmus import build
from ..fmus.build import FMI3_SUBDIR  # where harness.fmus.build writes the FMI 3.0 FMUs


def validate_all(fmu_dir, out=print):
    """Validate every .fmu in fmu_dir and in its fmi3/ (the FMI 3.0 FMUs), and the arm FMUs built in
    their arms/<Name>-<hash>/ (build.build_arm); returns the number of problems.

    fmpy.validation.validate_fmu reads either version: the XML schema of its
    fmiVersion, variable names, ModelStructure, start values, causality and
    variability, units (FMI 3.0 also: one independent variable, unique value
    references).
    """
    from fmpy.validation import validate_fmu

    fmu_dir = Path(fmu_dir)
    paths = [path for folder in (fmu_dir, fmu_dir / FMI3_SUBDIR)
             for path in sorted(folder.glob("*.fmu")) + sorted(folder.glob(build.ARMS_SUBDIR + "/*/*.fmu"))]
    if not paths:
        out("no FMUs in %s: run `python -m harness build` first" % fmu_dir)
        return 1
    total = 0
    for path in paths:
        try:
            problems = validate_fmu(str(path))
        except Exception as exc:  # a broken archive is a problem to report, not a crash
            problems = ["cannot be read: %s" % exc]
        total += len(problems)
        name = path.relative_to(fmu_dir).as_posix()   # Manipulator.fmu, fmi3/Manipulator.fmu, arms/A-<hash>/A.fmu
        if problems:
            out("FAIL  %s: %d problem(s)" % (name, len(problems)))
            for problem in problems:
                out("      - %s" % problem)
        else:
            out("ok    %s" % name)
    if fmu_dir.resolve() == build.fmu_dir().resolve():
        from . import c_host

        total += c_host.check_all(out)
    else:
        out("skipped     C host check: it steps the FMUs the scenarios use, in %s" % build.fmu_dir())
    return total
