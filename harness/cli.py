"""Command-line entry point: one subcommand per job."""

import argparse
import sys
from pathlib import Path

from .fmus import build, locations


class UsageError(Exception):
    """Bad input from the user: reported in one line, exit code 2."""


def _cmd_build(args):
    from .cosim import native

    if args.out is not None:
        locations.use_output(args.out)
    try:
        locations.writable()   # before any work: one line naming the folder
    except locations.LocationError as exc:
        raise UsageError(exc) from None
    if args.urdf is not None or args.arm is not None:
        return _build_arm(args)
    if args.tool or args.base or args.name or args.lock:
        raise UsageError("--tool, --base, --name and --lock read a URDF: give --urdf FILE")
    try:
        build.build_all(force=args.force, versions=build.FMI_VERSIONS)   # fmus/ (FMI 2.0) and fmus/fmi3/
        _build_built_in_arms(args.force)
        if args.force:
            native.library_path(locations.native_dir()).unlink(missing_ok=True)
        native.build(locations.native_dir(), shown=locations.shown)   # the native stepping loop, if a C compiler is there; never required
    except OSError as exc:  # e.g. a folder inside the FMU folder that cannot be written
        raise UsageError("the build failed: %s" % exc) from None
    return 0


def _build_built_in_arms(force):
    """The built-in chain arms' FMUs (fmus/arms/; harness.core.arms.chain_arms)."""
    from .core import arms

    for arm in arms.chain_arms():
        build.build_arm(arm.table, versions=build.FMI_VERSIONS, force=force)


def _build_arm(args):
    """`build --urdf FILE` / `build --arm NAME`: one arm's plant and controller FMUs, both FMI versions."""
    from .fmus import arm_tables, urdf

    if args.urdf is not None and args.arm is not None:
        raise UsageError("give --urdf FILE or --arm NAME, not both")
    if args.arm is not None:
        if args.tool or args.base or args.name or args.lock:
            raise UsageError("--tool, --base, --name and --lock read a URDF; a built-in arm's table is fixed")
        if args.arm not in arm_tables.names():
            raise UsageError("--arm %s: the built-in arms are %s" % (args.arm, ", ".join(arm_tables.names())))
        table = arm_tables.load(args.arm)
    else:
        locked = {}
        for item in args.lock:
            joint, eq, value = item.partition("=")
            try:
                locked[joint.strip()] = float(value)
            except ValueError:
                raise UsageError("--lock %s: expected JOINT=VALUE, the value in rad or m" % item) from None
            if not eq or not joint.strip():
                raise UsageError("--lock %s: expected JOINT=VALUE, the value in rad or m" % item)
        try:
            # by its absolute path, as a scenario's [plant] urdf is read: one file, one table, one folder
            table = urdf.read(str(Path(args.urdf).expanduser().resolve()), tool=args.tool, base=args.base,
                              locked=locked or None, name=args.name)
        except urdf.UrdfError as exc:
            raise UsageError(str(exc)) from None
    try:
        build.build_arm(table, versions=build.FMI_VERSIONS, force=args.force)
    except OSError as exc:
        raise UsageError("the build failed: %s" % exc) from None
    return 0


def _cmd_validate(args):
    from .interop.validate import validate_all

    folder = Path(args.dir) if args.dir else locations.output_root()
    if not any(folder.glob("*.fmu")) and not any(folder.glob(build.FMI3_SUBDIR + "/*.fmu")):
        raise UsageError(locations.missing("no FMUs in %s" % folder) if not args.dir else
                         "no FMUs in %s: build them there with `python -m harness build --out %s`" % (folder, folder))
    problems = validate_all(folder)
    if problems:
        print(f"{problems} problem(s)", file=sys.stderr)
        return 1
    return 0


def _animation_path(given):
    """--animate's FILE.gif as an absolute path (a relative one from the current folder)."""
    if given is None:
        return None
    path = Path(given)
    if path.suffix.lower() != ".gif":
        raise UsageError(f"--animate {given}: the animation is a GIF, give a FILE.gif")
    return path.resolve()


def _write_animation(path, table, prepared, name):
    """Write the arm's GIF of the run's full-rate table (a planar arm's link lengths from the scenario's
    [plant]; the spatial arm in 3-D from its joint origins); print the path."""
    from .report import arm, arm3d

    plant = prepared.scenario["plant"]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if prepared.arm.three_d:
            frames = arm3d.animate(path, table, title=f"{name}, {prepared.arm.name.upper()}")
        else:
            frames = arm.animate(path, table, arm.plant_lengths(plant),
                                 title=f"{name}, {prepared.arm.joints} links")
    except (OSError, ValueError) as exc:
        raise UsageError(f"--animate {path}: {exc}") from None
    print(f"animation: {frames} frames -> {path}")


def _cmd_run(args):
    from .core import run, scenario, signals
    from .cosim.fmi import FmuError

    gif = _animation_path(args.animate)  # a bad suffix is refused before anything runs
    try:
        prepared = run.Prepared(args.scenario, args.set, args.reference_csv)
    except (scenario.ScenarioError, run.RunError, signals.SignalError) as exc:
        raise UsageError(exc) from None
    try:
        res = run.execute(prepared, args.out)
    except run.RunError as exc:
        raise UsageError(exc) from None
    except (OSError, FmuError) as exc:  # loading or initializing an FMU failed
        raise UsageError(exc) from None
    name = res.report.get("name") or args.scenario
    if res.ok:
        print(f"{name}: ok, {res.steps} steps in {res.wall_time_s:.2f} s ({res.loop} loop); "
              f"{res.arm.summary(res.kpis)} -> {args.out}")
    else:
        print(f"{name}: FAILED at t = {res.failed_at} s ({res.loop} loop): {res.reason} "
              f"(results so far in {args.out})", file=sys.stderr)
    if gif is not None:  # a failed run too: the GIF shows what ran
        _write_animation(gif, res.series, prepared, name)
    return 0 if res.ok else 1


def _cmd_export_ssp(args):
    from .interop import ssp, system

    try:
        sets = args.set + (["simulation.fmi=%d" % args.fmi] if args.fmi else [])
        sysm = system.from_scenario(args.scenario, sets)
        out = ssp.export(sysm, args.out)
    except (system.SystemError, ssp.SspError, OSError) as exc:
        raise UsageError(exc) from None
    names = ", ".join(c.name for c in sysm.components)
    print(f"{sysm.name} -> {out}: components {names}, {len(sysm.connections)} connections, {sysm.start:g} s "
          f"to {sysm.stop:g} s, fixed step {sysm.step:g} s")
    return 0


def _cmd_bench(args):
    from . import bench

    if args.engines:
        from .interop import system

        try:
            bench.bench_engines(repeats=args.repeats)
        except system.SystemError as exc:
            raise UsageError(exc) from None
        except RuntimeError as exc:  # an engine's timing process failed
            print(f"error: {exc}", file=sys.stderr)
            return 1
        return 0
    if args.campaign:
        from .studies.campaign import CampaignError

        try:
            result = bench.bench_campaign(args.campaign, jobs=args.jobs, speedup=args.speedup, loops=args.loops)
        except CampaignError as exc:
            raise UsageError(exc) from None
        print(bench.format_campaign_bench(result))
        return 0
    if args.ur5 or args.ur5_steps:
        if args.ur5:
            bench.bench_ur5(rounds=args.rounds)
        if args.ur5_steps:
            bench.step_accuracy()
        return 0
    only = [fn for flag, fn in ((args.links, bench.bench_links), (args.loader, bench.bench_loader),
                                (args.ur5_loop, bench.bench_ur5_loop), (args.fmi, bench.bench_fmi),
                                (args.arms, bench.bench_arms)) if flag]
    if only:   # the first of them asked for, alone
        only[0](rounds=args.rounds)
        return 0
    bench.bench_steps(rounds=args.rounds)
    bench.bench_fmi(rounds=args.rounds)
    bench.bench_links(rounds=args.rounds)
    return 0


def _prog():
    """The command as the user typed it: `arm-cosim` or `python -m harness`."""
    return "arm-cosim" if Path(sys.argv[0]).name == "arm-cosim" else "python -m harness"


def _add_bench(sub):
    """The `bench` subcommand: which benchmark, and how many rounds."""
    p = sub.add_parser("bench", help="measure the co-simulation step against the raw FMI floor and the "
                                     "3-link arm's against the 2-link's, or a whole campaign (--campaign thesis)")
    p.add_argument("--campaign", metavar="NAME", help="time a whole campaign instead (e.g. thesis)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes for --campaign")
    p.add_argument("--speedup", action="store_true", help="with --campaign: also time --jobs 1 and report the ratio")
    p.add_argument("--loops", action="store_true",
                   help="with --campaign: time it with the Python stepping loop, then the native one, and the ratio")
    p.add_argument("--rounds", type=int, default=5,
                   help="alternating rounds (harness vs floor: 10 000 steps each; --links: 5000 steps per "
                        "controller and arm)")
    p.add_argument("--links", action="store_true",
                   help="only the 3-link arm against the 2-link (CV-SMC and RV-SMC: the master's loop, and "
                        "each FMU's doStep alone), which the default output also ends with")
    p.add_argument("--loader", action="store_true",
                   help="only the FMUs' binary per call: the loader and wrapper against the wrapper alone "
                        "and pythonfmu's own library (getReal, setReal, doStep; FMI 2.0 and 3.0)")
    p.add_argument("--fmi", action="store_true",
                   help="only the FMI 3.0 FMUs' loop against the FMI 2.0 ones', which the default output also has")
    p.add_argument("--arms", action="store_true",
                   help="alone: the chain arms' cost, the 6-joint UR10's and the 7-joint Panda's plant and controller "
                        "doStep and closed loop, per joint 7/6 (docs/performance.md, \"The chain arms\")")
    p.add_argument("--ur5-loop", action="store_true",
                   help="only the UR5's closed loop (QuatSmc and RvSmc6, FMI 2.0 and 3.0): steps per second")
    p.add_argument("--engines", action="store_true",
                   help="instead: harness (Jacobi) vs libcosim vs Ecos on the same exported loop, pinned "
                        "to one CPU and not, each run in its own process")
    p.add_argument("--repeats", type=int, default=3, help="with --engines: runs per engine and pinning")
    p.add_argument("--ur5", action="store_true",
                   help="only the UR5 plant: its doStep alone at max_step = 1e-4 s and its physics calls "
                        "(mass matrix, bias, forward dynamics)")
    p.add_argument("--ur5-steps", action="store_true",
                   help="only the UR5 plant's accuracy against its max_step (1e-4 to 2e-3 s, against 1e-5 s) "
                        "on a free swing and a PD motion of 1 s")
    p.set_defaults(func=_cmd_bench)


def make_parser():
    parser = argparse.ArgumentParser(
        prog=_prog(),
        description="FMI co-simulation of a 2-link arm under four controllers "
                    "(CV-SMC, RV-SMC, state feedback, PID).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("build", help="build every FMU into fmus/ (FMI 2.0) and fmus/fmi3/ (FMI 3.0), the built-in "
                                     "arms' into fmus/arms/; rebuilds what changed")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--urdf", metavar="FILE", help="build only the FMUs of this URDF's serial arm (the plant, the "
                                                  "quaternion CV-SMC and the RV-SMC), into fmus/arms/<Name>-<hash>/")
    p.add_argument("--tool", metavar="LINK", help="with --urdf: the tool link (default the end of the one serial path)")
    p.add_argument("--base", metavar="LINK", help="with --urdf: the base link (default the root)")
    p.add_argument("--name", metavar="NAME", help="with --urdf: the arm's name (default the URDF's robot name)")
    p.add_argument("--lock", metavar="JOINT=VALUE", action="append", default=[],
                   help="with --urdf: hold a joint at VALUE [rad or m] (repeatable)")
    p.add_argument("--arm", metavar="NAME", help="build only the FMUs of a built-in arm (ur3, ur5, ur10, panda)")
    p.add_argument("--out", metavar="DIR",
                   help="the FMU folder (default: $%s, else a checkout's fmus/, else fmus/ here); the other "
                        "commands find it through $%s" % (locations.ENV, locations.ENV))
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("validate", help="run FMPy's validation on every FMU in fmus/ and fmus/fmi3/, and step "
                                        "them in a plain C host with nothing of Python")
    p.add_argument("--dir", help="folder of .fmu files, and of FMI 3.0 ones in its fmi3/ (default: the FMU "
                                 "folder the build writes, fmus/)")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("run", help="run one scenario (a TOML file or a built-in name)",
                       description="Run one closed-loop scenario and write DIR/timeseries.csv, "
                                   "DIR/kpis.json and DIR/scenario.toml. Built-in names: "
                                   "thesis/<regulation|tracking>/<ideal|disturbance|uncertainty|noise|"
                                   "initial>/<cv_smc|rv_smc|sfc|pid>.")
    p.add_argument("scenario", help="scenario TOML file or built-in name")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scenario value (TOML syntax; a bare word is a string); repeatable")
    p.add_argument("--reference-csv", metavar="PATH", help="replace the reference by a t,x,y CSV table")
    p.add_argument("--animate", metavar="FILE.gif",
                   help="also write an animated GIF of the arm (its TCP trail and the reference), "
                        "also of a failed run")
    p.set_defaults(func=_cmd_run)

    _add_bench(sub)

    p = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (FMUs, .ssd, .ssv)",
                       description="Write SCENARIO's FMUs, connections, start values and experiment as an "
                                   "SSP 1.0 archive for other FMI tools (libcosim, Ecos, FMPy, ...). The "
                                   "FMUs must be built and current (`python -m harness build`).")
    p.add_argument("scenario", help="scenario TOML file or built-in name")
    p.add_argument("out", metavar="OUT.ssp", help="the archive to write")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scenario value (TOML syntax; a bare word is a string); repeatable")
    p.add_argument("--fmi", type=int, choices=(2, 3), help="the FMI version of the FMUs to pack (default: the "
                                                            "scenario's [simulation] fmi, 2 unless set)")
    p.set_defaults(func=_cmd_export_ssp)

    from . import campaign_cli  # campaign and report subcommands
    campaign_cli.add_parsers(sub, UsageError)
    return parser


def main(argv=None):
    parser = make_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def console(argv=None):
    """The `arm-cosim` console script and `python -m harness`: main, then end the process
    (harness.fmus.process.exit_process: as any program, unless pythonfmu's own FMU libraries are loaded)."""
    from .fmus.process import exit_process

    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors and --help
        code = exc.code
    exit_process(code)
