"""Subcommands `campaign` and `report`."""

import sys
from pathlib import Path

from .studies.campaign_file import CampaignError


def add_parsers(sub, usage_error):
    """Register the campaign-related subcommands on the argparse subparsers `sub`."""
    from .studies.campaign_file import builtin_gains, builtin_names

    p = sub.add_parser(
        "campaign", help="run a set of scenarios (the thesis matrix, or a campaign TOML file)",
        description="Run a campaign into DIR: DIR/runs/<problem>/<variant>/<controller>/ per run, "
                    "DIR/summary.csv and summary.json, DIR/report.md and report.html. Built-in campaigns: "
                    "%s. A campaign file is a TOML table (see docs/campaigns.md, or "
                    "harness/campaigns/*.toml)." % ", ".join(builtin_names()))
    p.add_argument("name", metavar="NAME", help="built-in campaign name or campaign TOML file")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--jobs", type=int, metavar="N", help="local worker processes (default: one per CPU)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on this Dask distributed scheduler instead of locally")
    p.add_argument("--resume", action="store_true",
                   help="complete a campaign in DIR: run the runs missing there and those that ended in "
                        "error (the harness could not run them)")
    p.add_argument("--retry-failed", action="store_true",
                   help="with or without --resume: also rerun the runs whose simulation failed")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scenario value in every run (after the campaign's own); repeatable")
    p.add_argument("--gains", metavar="TUNED.toml",
                   help="run with these gains (a `tune` output: one table per problem and controller), "
                        "instead of the campaign's own gains file or the thesis's; a file, or a built-in "
                        "gains file: %s" % ", ".join(builtin_gains()))
    p.add_argument("--compare", metavar="DIR2",
                   help="in the report, each claim's verdict beside the one of the campaign in DIR2 "
                        "(e.g. the thesis-gains study)")
    _add_run_timeout(p)
    p.add_argument("--no-report", action="store_true", help="write the summary but not the report")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.set_defaults(func=lambda args: _cmd_campaign(args, usage_error))

    p = sub.add_parser("report", help="rebuild DIR/report.md and report.html from a campaign's saved runs",
                       description="Rebuild DIR/summary.*, DIR/report.md, DIR/report.html and DIR/figures/ "
                                   "from the runs saved in DIR (no simulation).")
    p.add_argument("dir", metavar="DIR", help="campaign output folder")
    p.add_argument("--jobs", type=int, metavar="N", help="processes drawing figures (default: one per CPU)")
    p.add_argument("--compare", metavar="DIR2",
                   help="each claim's verdict beside the one of the campaign in DIR2, and what changed")
    p.set_defaults(func=lambda args: _cmd_report(args, usage_error))

    from .studies.tune import SPATIAL_TARGETS, TARGETS
    from .core.thesis import CONTROLLERS
    p = sub.add_parser(
        "tune", help="tune every controller to one settling time from its worst start (the thesis's method)",
        description="For each controller, find the time scale a of its gains (every gain times a^n, n its "
                    "time exponent) at which the settling time of |z| from the worse of the problem's two "
                    "starts (ideal, initial) is the target within 2 %%: a log-grid sweep, then bisection. "
                    "Writes DIR/tuned.toml, DIR/tune.csv, DIR/tune-<problem>.png and the runs under DIR/runs/. "
                    "Targets: %s; a campaign of the UR5 (--campaign spatial): %s, the tool pose settled."
                    % (", ".join("%s %g s" % kv for kv in TARGETS.items()),
                       ", ".join("%s %g s" % kv for kv in SPATIAL_TARGETS.items())))
    p.add_argument("problems", nargs="+", metavar="PROBLEM", help="regulation and/or tracking")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--target", type=float, metavar="S", help="settling time to reach [s] (default: the thesis's)")
    p.add_argument("--controllers", metavar="LIST",
                   help="comma-separated (default: %s, or the campaign's)" % ",".join(CONTROLLERS))
    p.add_argument("--campaign", metavar="NAME",
                   help="tune the controllers of this campaign (built-in name or file) as it runs them: "
                        "its set, its controllers' and its ideal and initial variants' (e.g. redundant, "
                        "the 3-link arm; spatial, the UR5)")
    p.add_argument("--jobs", type=int, metavar="N", help="local worker processes (default: one per CPU)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler instead")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scenario value in every run; repeatable")
    _add_run_timeout(p)
    p.set_defaults(func=lambda args: _cmd_tune(args, usage_error))


def _add_run_timeout(p):
    p.add_argument("--run-timeout", type=float, metavar="SECONDS",
                   help="stop a run that takes longer than this wall time, kill its worker and count it an "
                        "error (--resume reruns it); default: max(60 s, 1 ms per co-simulation step) "
                        "(docs/campaigns.md)")


def _check_backend(args, usage_error):
    if args.run_timeout is not None and not args.run_timeout > 0:  # also NaN
        raise usage_error("--run-timeout must be a positive number of seconds")
    if args.jobs is not None and args.jobs < 1:
        raise usage_error("--jobs must be at least 1")
    if args.jobs is not None and args.scheduler:
        raise usage_error("--jobs sizes the local pool; with --scheduler the cluster's workers run the runs")
    if args.scheduler and "://" not in args.scheduler:
        raise usage_error("--scheduler takes an address like tcp://HOST:PORT, got %r" % args.scheduler)


def _cmd_campaign(args, usage_error):
    from . import api
    from .studies import campaign, campaign_run
    from .studies.interrupt import Interrupted

    _check_backend(args, usage_error)
    try:
        if args.compare:  # before any run: a bad folder to compare with is bad input
            from .studies import results
            results.read_meta(args.compare)
        camp = campaign.load(args.name, args.set, gains=args.gains)
        res = api.run_campaign(camp, args.out, jobs=args.jobs, scheduler=args.scheduler, resume=args.resume,
                               retry_failed=args.retry_failed, progress=not args.quiet,
                               make_report=not args.no_report, compare=args.compare,
                               run_timeout=args.run_timeout)
    except CampaignError as exc:
        raise usage_error(exc) from None
    except Interrupted as exc:
        print(exc.message(), file=sys.stderr)
        return exc.exit_code
    except campaign_run.DiskFull as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 1
    print("%s: %d runs (%d ok, %d failed, %d error, %d missing; %d run now, %d already done) in %.1f s "
          "on %s -> %s" % (camp.name, res["runs"], res["ok"], res["failed"], res["error"], res["missing"],
                           res["ran"], res["skipped"], res["wall_s"], res["backend"], args.out))
    if res["runs"] != res["ok"]:
        for line in campaign_run.format_reasons(res["reasons"]):
            print(line, file=sys.stderr)
        print("every run that is not ok is listed with its reason in %s and the report; --resume reruns "
              "errors, --retry-failed failed runs too" % (Path(args.out) / "summary.csv"), file=sys.stderr)
        return 1
    return 0


def _cmd_report(args, usage_error):
    from .studies import results
    from .report import page as report

    if args.jobs is not None and args.jobs < 1:
        raise usage_error("--jobs must be at least 1")
    try:
        results.write_summary(args.dir)
        paths = report.build(args.dir, jobs=args.jobs, compare=args.compare)
    except CampaignError as exc:
        raise usage_error(exc) from None
    print("report: %s, %s" % (paths["md"], paths["html"]))
    return 0


def _cmd_tune(args, usage_error):
    from .studies import tune

    _check_backend(args, usage_error)
    controllers = None if args.controllers is None else [c.strip() for c in args.controllers.split(",") if c.strip()]
    try:
        done = tune.tune(args.problems, args.out, target=args.target, controllers=controllers, jobs=args.jobs,
                         scheduler=args.scheduler, sets=args.set, campaign=args.campaign,
                         run_timeout=args.run_timeout)
    except (tune.TuneError, CampaignError) as exc:
        raise usage_error(exc) from None
    entries = done.entries
    from .report import figures
    for problem in dict.fromkeys(s.problem for s in done.searches):
        figures.fig_tune(Path(args.out) / ("tune-%s.png" % problem),
                         [s for s in done.searches if s.problem == problem], entries)
    for (problem, controller), e in entries.items():
        ts = e.get("settling_time")
        print("%-10s %-7s a = %-10s settling %s s from %s start, %d evaluations: %s"
              % (problem, controller, "%.6g" % e["time_scale"] if e.get("time_scale") else "-",
                 "%.4g" % ts if isinstance(ts, float) else "-", e.get("worst_start", "-"), e["evaluations"],
                 e["status"]))
    print("tuned %d controller(s) in %.1f s (%d runs, %d rounds, %s) -> %s"
          % (len(entries), done.wall_s, done.runs, done.rounds, done.backend,
             Path(args.out) / "tuned.toml"))
    return 0 if all(e["status"] == "ok" for e in entries.values()) else 1
