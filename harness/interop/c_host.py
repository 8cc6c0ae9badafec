"""The FMUs in a plain C host: nothing preloaded, no PYTHONHOME, no python3 on PATH.

`fmi_host.c` is an FMI 2.0 / 3.0 co-simulation host that knows nothing of
Python. `check_all` (run by `python -m harness validate`) steps, in a child
process of it, the closed loops of `LOOPS`, which together hold every FMU the
project builds, in both FMI versions, each as the diagram of FMUs that
`export-ssp` writes, and compares every output at every step with the
harness's Gauss-Seidel run of the same diagram: equal bit for bit. The arm FMUs
built under the FMU folder's arms/ (harness.fmus.build.build_arm) are checked too,
each controller in a loop with its arm's plant (`arm_diagrams`).
"""

import os
import sys
import subprocess
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from ..fmus import fmu_binary, locations
from ..fmus.fmu_binary import cache_dir, c_compiler, fmi_headers, digest

SOURCE = Path(fmu_binary.__file__).resolve().parent / "fmi_host.c"   # compiled by the build's C compiler
STEPS = 100
# Every FMU in a closed loop with states and references that make sense, all at one rate (the C host's
# loop has one): the thesis's four controllers, sensor noise, the 3-link arm, the hardware devices at the
# base step, the UR5.
LOOPS = (
    ("thesis/tracking/ideal/cv_smc", ()),
    ("thesis/tracking/ideal/rv_smc", ()),
    ("thesis/tracking/noise/sfc", ()),
    ("thesis/tracking/ideal/pid", ("hardware.preset=lab", "controller.step=1e-4")),
    ("thesis/tracking/ideal/cv_smc", ("plant.links=3",)),
    ("thesis/tracking/ideal/rv_smc", ("plant.links=3", "controller.d_null=20.0")),
    ("thesis/tracking/ideal/cv_smc", ("plant.links=3", "hardware.preset=lab", "controller.step=1e-4")),
    ("spatial/tracking/ideal/cv_smc", ()),
    ("spatial/tracking/ideal/rv_smc", ()),
    # the spatial arms' encoders and actuators, of 6 joints (the UR5's) and 7 (the Panda's)
    ("spatial/tracking/ideal/cv_smc", ("hardware.preset=lab",)),
    ("arms/panda-tracking/ideal/rv_smc", ("hardware.preset=lab",)),
)


class HostError(RuntimeError):
    """The C host could not be built or did not run the loop (one line)."""


def host(folder=None):
    """The compiled host (cached by source), or None where there is no C compiler."""
    cc = c_compiler()
    if cc is None:
        return None
    folder = cache_dir() if folder is None else Path(folder)
    path = folder / ("fmi_host-%s" % digest(SOURCE.read_bytes(), cc))
    if path.is_file():
        return path
    folder.mkdir(parents=True, exist_ok=True)
    part = path.with_suffix(".part%d" % os.getpid())
    done = subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(fmi_headers()),
                           "-o", str(part), str(SOURCE), "-ldl"], capture_output=True, text=True)
    if done.returncode:
        raise HostError("the C host did not compile: %s" % (done.stderr.strip().splitlines() or ["?"])[-1])
    part.replace(path)
    return path


def bare_environment(folder):
    """A child's environment with nothing of Python: PATH is an empty folder, nothing else is set."""
    empty = Path(folder) / "empty-bin"
    empty.mkdir(exist_ok=True)
    return {"PATH": str(empty)}


class Extracted:
    """An FMU unpacked for the C host: its binary, resources location and token, variables by name."""

    def __init__(self, fmu, folder):
        from fmpy import read_model_description

        md = read_model_description(str(fmu))
        self.version = 3 if md.fmiVersion.startswith("3") else 2
        with zipfile.ZipFile(fmu) as z:
            z.extractall(folder)
        ident = md.coSimulation.modelIdentifier
        platform = "x86_64-linux" if self.version == 3 else "linux64"
        self.library = Path(folder) / "binaries" / platform / (ident + ".so")
        resources = Path(folder) / "resources"
        self.resources = str(resources) + os.sep if self.version == 3 else resources.as_uri()
        self.token = md.guid
        self.variables = {v.name: v for v in md.modelVariables}

    def setting(self, index, name, value):
        """The host option that sets variable `name` to `value` in initialization mode."""
        v = self.variables[name]
        flag = {"Real": "-P", "Float64": "-P", "Integer": "-Q", "Int32": "-Q", "Enumeration": "-Q",
                "Boolean": "-B", "String": "-S"}.get(v.type)
        if flag is None:
            raise HostError("%s: the C host sets no %s variables" % (name, v.type))
        text = value if flag == "-S" else repr(float(value)) if flag == "-P" else str(int(value))
        return [flag, "%d:%d=%s" % (index, v.valueReference, text)]


def loop_arguments(diagram, folder):
    """The C host's arguments for a one-rate diagram of FMUs, and the "comp.var" of each printed column."""
    if any(c.factor != 1 for c in diagram.components):
        raise HostError("%s: the C host steps every FMU at one rate" % diagram.name)
    index = {c.name: i for i, c in enumerate(diagram.components)}
    fmus = [Extracted(c.path, Path(folder) / ("fmu%d" % i)) for i, c in enumerate(diagram.components)]
    args, columns = [], []
    for i, (c, f) in enumerate(zip(diagram.components, fmus)):
        for name, value in c.parameters.items():
            args += f.setting(i, name, value)
        outputs = c.outputs if c.outputs is not None else [
            n for n, v in f.variables.items() if v.causality == "output" and v.type in ("Real", "Float64")]
        for name in outputs:
            args += ["-O", "%d:%d" % (i, f.variables[name].valueReference)]
            columns.append("%s.%s" % (c.name, name))
    for con in diagram.connections:
        if con.noise is not None:
            raise HostError("%s: the C host adds no noise to a connection" % diagram.name)
        (s, sv), (d, dv) = con.src.split(".", 1), con.dst.split(".", 1)
        args += ["-C", "%d:%d=%d:%d" % (index[d], fmus[index[d]].variables[dv].valueReference,
                                       index[s], fmus[index[s]].variables[sv].valueReference)]
    args += [str(diagram.n_steps), repr(diagram.step)]
    for f in fmus:
        args += [str(f.library), f.resources, f.token]
    return args, columns


def run(diagram, executable=None, extra=()):
    """Step the diagram in the C host, in a bare environment: {"comp.var": array} at every step, and stderr."""
    executable = executable or host()
    with tempfile.TemporaryDirectory(prefix="armchost_") as tmp:
        args, columns = loop_arguments(diagram, tmp)
        done = subprocess.run([str(executable), *extra, *args], capture_output=True, text=True, timeout=600,
                              env=bare_environment(tmp), cwd=tmp)
    if done.returncode != 0:
        last = [line for line in done.stderr.splitlines() if line.strip()][-3:]
        raise HostError("%s: the C host exited %d: %s" % (diagram.name, done.returncode, " | ".join(last)))
    rows = [line.split() for line in done.stdout.splitlines() if not line.startswith("run ")]
    table = np.array([[float(x) for x in row[3:]] for row in rows])
    out = {"time": np.array([float(row[1]) for row in rows]), "status": np.array([int(row[2]) for row in rows])}
    out.update({name: table[:, j] for j, name in enumerate(columns)})
    return out, done.stderr


def harness_run(diagram):
    """The harness's Gauss-Seidel run of the same diagram: {"comp.var": array}."""
    from ..cosim.master import Master

    with Master(diagram, ordering="gauss-seidel", native_dir=locations.native_dir()) as m:
        result = m.run()
    if result.status != "ok":
        raise HostError("%s: the harness run %s: %s" % (diagram.name, result.status, result.reason))
    return dict({"time": np.asarray(result.time)}, **result.signals())


def loop_diagram(name, sets, fmi):
    """The FMU-only diagram of a scenario, STEPS steps long, FMI version fmi (2 or 3)."""
    from ..core import run as _run

    base = _run.Prepared(name, list(sets) + ["simulation.fmi=%d" % fmi])
    step = base.scenario["simulation"]["step"]
    prepared = _run.Prepared(name, list(sets) + ["simulation.fmi=%d" % fmi, "simulation.stop=%r" % (STEPS * step)])
    diagram = prepared.diagram("fmus")
    diagram.name = "%s%s (FMI %d.0)" % (name, "".join(" --set " + s for s in sets), fmi)
    return diagram


def compare(diagram, executable=None):
    """(FMU names, worst |C host - harness| over every output and step, whether equal bit for bit)."""
    got, _ = run(diagram, executable)
    want = harness_run(diagram)
    # The record's rows (harness/cosim/plan.py): a component that feeds a later one in the same step
    # holds at row k what it published after stepping from t_k, which the C host prints at step k + 1.
    order = {c.name: i for i, c in enumerate(diagram.components)}
    ahead = {con.src.split(".", 1)[0] for con in diagram.connections
             if order[con.src.split(".", 1)[0]] < order[con.dst.split(".", 1)[0]]}
    worst, exact = 0.0, True
    for key, column in got.items():
        if key in ("time", "status"):
            continue
        ref = want[key]
        if key.split(".", 1)[0] in ahead:
            column, ref = column[1:], ref[:-1]
        if len(ref) != len(column):
            raise HostError("%s: %s has %d rows in the C host, %d in the harness" % (diagram.name, key, len(column),
                                                                                      len(ref)))
        exact = exact and np.array_equal(column, ref)
        worst = max(worst, float(np.max(np.abs(column - ref))))
    return [Path(c.path).name for c in diagram.components], worst, exact


ARM_STEP = 1e-3   # s: an arm loop's step (the arm plant's max_step is 2e-3 s)


def _arm_start(plant):
    """(the plant's start parameters, its tool pose at that start as the 19 reference values) of an
    arm plant FMU: every revolute joint at +-0.2 rad (alternating), prismatic ones at 0, at rest;
    the pose from the plant's own outputs after initialization, through the harness."""
    from fmpy import read_model_description

    from ..cosim.diagram import Component, Diagram

    units = {v.name: v.unit for v in read_model_description(str(plant)).modelVariables}
    n = sum(1 for name in units if name.startswith("theta") and name.endswith("_0"))
    start = {"theta%d_0" % k: (0.2 if k % 2 else -0.2) if units["theta%d_0" % k] == "rad" else 0.0
             for k in range(1, n + 1)}
    pose = ["x", "y", "z", "qw", "qx", "qy", "qz"]
    alone = Diagram("start pose", [Component("plant", plant, dict(start), outputs=pose)], [], 0.0, ARM_STEP, ARM_STEP)
    signals = harness_run(alone)
    x, y, z, qw, qx, qy, qz = (float(signals["plant." + c][0]) for c in pose)
    # the point 20 mm off in x, the orientation held, at rest
    reference = dict(zip(("x_ref", "y_ref", "z_ref", "qw_ref", "qx_ref", "qy_ref", "qz_ref"),
                         (x + 0.02, y, z, qw, qx, qy, qz)))
    return n, start, reference


def arm_diagrams(fmi):
    """Per arm built under the FMI version's (2 or 3) FMU folder, a loop of each of its controllers with
    its plant, STEPS steps of ARM_STEP: the FMU-only diagrams the C host steps."""
    from ..cosim.diagram import Component, Connection, Diagram
    from ..fmus import build

    diagrams = []
    folders = sorted({path.parent for path in build.arm_fmus("%d.0" % fmi)})
    for folder in folders:
        name = folder.name.rsplit("-", 1)[0]
        plant = folder / (name + ".fmu")
        if not plant.is_file():
            continue
        n, start, reference = _arm_start(plant)
        for ctrl in sorted(p for p in folder.glob("*.fmu") if p != plant):
            wires = ([Connection("plant.%s%d" % (v, k), "ctrl.%s%d" % (v, k)) for v in ("theta", "omega")
                      for k in range(1, n + 1)]
                     + [Connection("ctrl.tau%d" % k, "plant.tau%d" % k) for k in range(1, n + 1)])
            diagram = Diagram("%s/%s (FMI %d.0)" % (folder.relative_to(build.fmu_dir("%d.0" % fmi)).as_posix(),
                                                     ctrl.stem, fmi),
                              [Component("ctrl", ctrl, dict(reference)), Component("plant", plant, dict(start))],
                              wires, 0.0, STEPS * ARM_STEP, ARM_STEP)
            diagrams.append(diagram)
    return diagrams


def check_all(out=print):
    """Step every loop of LOOPS and of arm_diagrams in the C host, both FMI versions; returns the number of
    problems."""
    try:
        executable = host()
    except HostError as exc:
        out("FAIL  C host: %s" % exc)
        return 1
    if executable is None:
        out("skipped     C host check: no C compiler ($CC, cc, gcc, clang)")
        return 0
    problems = 0
    for fmi in (2, 3):
        try:
            arms = arm_diagrams(fmi)
        except (HostError, ValueError, OSError) as exc:
            out("FAIL  C host: the arm FMUs: %s" % exc)
            arms, problems = [], problems + 1
        makers = [lambda name=name, sets=sets: loop_diagram(name, sets, fmi) for name, sets in LOOPS]
        makers += [lambda diagram=diagram: diagram for diagram in arms]
        for make in makers:
            try:
                diagram = make()
                fmus, worst, exact = compare(diagram, executable)
            except (HostError, ValueError, OSError) as exc:
                out("FAIL  C host: %s" % exc)
                problems += 1
                continue
            if exact:
                out("ok    C host: %s: %s, %d steps, equal to the harness bit for bit"
                    % (diagram.name, ", ".join(fmus), STEPS))
            else:
                out("FAIL  C host: %s: differs from the harness by up to %.3g" % (diagram.name, worst))
                problems += 1
    return problems


def main(argv=None):
    """`python -m harness.interop.c_host NAME [--set K=V]... [--fmi 3]`: the scenario's loop in the C
    host, the command it ran, and how it compares with the harness."""
    import argparse
    import shlex

    parser = argparse.ArgumentParser(prog="python -m harness.interop.c_host",
                                     description="Step a built-in scenario's FMU-only loop (%d steps) in the "
                                                 "plain C host and compare it with the harness." % STEPS)
    parser.add_argument("name")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--fmi", type=int, choices=(2, 3), default=2)
    args = parser.parse_args(argv)
    try:
        executable = host()
        if executable is None:
            print("no C compiler: the C host cannot be built")
            return 2
        diagram = loop_diagram(args.name, args.set, args.fmi)
        with tempfile.TemporaryDirectory(prefix="armchost_") as tmp:
            host_args, _ = loop_arguments(diagram, tmp)
        print("ran: env -i PATH=<an empty folder> %s" % shlex.join([executable.name, *host_args[:6], "..."]))
        fmus, worst, exact = compare(diagram, executable)
    except (HostError, ValueError) as exc:
        print("error: %s" % exc)
        return 2
    print("%s: %s, %d steps: %s" % (diagram.name, ", ".join(fmus), STEPS,
                                   "equal to the harness bit for bit" if exact else "differs by up to %.3g" % worst))
    return 0 if exact else 1


if __name__ == "__main__":
    sys.exit(main())
