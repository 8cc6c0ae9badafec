"""The harness's fixed sets of choices, each with one home: the scenario checks, the master, the
stepping loops and the bench import them from here."""

ORDERINGS = ("gauss-seidel", "jacobi")   # how the master steps its components (harness.cosim.master)
LOOPS = ("auto", "native", "python")     # [simulation] loop: which stepping loop; auto = native when built
STEPPING_LOOPS = LOOPS[1:]               # the loops that actually run
FMI_VERSIONS = (2, 3)                    # [simulation] fmi: the FMI version of the project's FMUs
ON_SINGULAR = ("fail", "warn")           # [simulation] on_singular: a guarded singularity fails the run, or not


def fmi_label(version):
    """An FMI version as the standard writes it: 2 -> "2.0"."""
    return "%d.0" % version


__all__ = ["ORDERINGS", "LOOPS", "STEPPING_LOOPS", "FMI_VERSIONS", "ON_SINGULAR", "fmi_label"]
