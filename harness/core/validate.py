"""FMPy's validation of every built FMU."""

from pathlib import Path


def validate_all(fmu_dir, out=print):
    """Validate every .fmu in fmu_dir; returns the number of problems found."""
    from fmpy.validation import validate_fmu

    paths = sorted(Path(fmu_dir).glob("*.fmu"))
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
        if problems:
            out("FAIL  %s: %d problem(s)" % (path.name, len(problems)))
            for problem in problems:
                out("      - %s" % problem)
        else:
            out("ok    %s" % path.name)
    return total
