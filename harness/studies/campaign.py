"""Campaigns: many runs of one study, on a local process pool or a Dask cluster.

A campaign is the product of axes over a base scenario:

    problem x variant x controller [x sweep values ...] [x Monte Carlo sample]

Built-in campaigns are the TOML files in harness/campaigns/ (`thesis`: the
thesis's matrix, 2 problems x 5 variants x 4 controllers); any other TOML
file with the same keys defines another:

    name = "mass-sweep"
    description = "..."
    problems = ["regulation"]            # thesis problems (default: both)
    variants = ["ideal", "heavy"]        # thesis variants or ones defined below
    controllers = ["cv_smc", "pid", "cv_smc_eq"]
    set = ["simulation.stop=0.5"]        # --set overrides applied to every run
    store_decimation = 10                # store every 10th sample of timeseries.csv

    [variant.heavy]                      # a variant: a thesis variant plus overrides
    from = "ideal"                       # default: the name itself if a thesis variant, else ideal
    set = ["plant.m2=3.0"]

    [controller.cv_smc_eq]               # a controller: a thesis controller plus overrides
    from = "cv_smc"
    set = ["controller.law=equivalent"]

    [[sweep]]                            # a product axis over explicit values
    key = "controller.k"                 # section.key of the scenario
    values = [500.0, 750.0]
    name = "k"                           # axis name (default: the key)

    [monte_carlo]                        # N samples; every draw below is one value per sample
    samples = 20
    seed = 1
    [[monte_carlo.draw]]
    key = "plant.m1"
    dist = "uniform"                     # low/high, or spread: nominal * (1 +- spread)
    spread = 0.2
    [[monte_carlo.draw]]
    key = "plant.m2"
    dist = "normal"                      # std or rel_std (of nominal); mean default nominal; min/max clip
    rel_std = 0.1
    [[monte_carlo.draw]]
    key = "noise.seed"
    dist = "seed"                        # an integer seed per sample

Instead of the thesis matrix, `base = "file.toml"` (relative to the campaign
file) names one scenario as the base; `problem` labels it (default: the file
name), and variants and controllers are then only those defined by tables
(defaults: one variant `base`, one controller named by the base's type).

The order of overrides on a run: its controller's `set` (what the controller
is: a law, a d_null), the gains file's gains (tuned for that controller: `tune
--campaign` tunes it so), its variant's `set`, the campaign's `set` (then --set
of the command line), the sweep values, the Monte Carlo draws. A draw's nominal is the value the run's
scenario has after the others (for plant and controller parameters not in
the scenario, the FMU's start value). Each draw has its own random stream
(PCG64 seeded with [seed, crc32(key)]), and sample i uses the same standard
variate for every controller and variant (common random numbers).

Layout of DIR:
    campaign.json           the definition as resolved: axes, runs, fingerprint
    runs/<problem>/<variant>/<controller>[/<extra axes>]/
                            scenario.toml, timeseries.csv (decimated), kpis.json
                            (from every sample), envelope.csv (harness.core.series);
                            a run the harness could not run, or lost, has its
                            scenario.toml and a kpis.json with status "error"
    summary.csv, summary.json   one row per run: axes, status, reason, KPIs
    summary_mc.csv          Monte Carlo statistics (if the campaign has samples)
    fronts.csv              error-effort fronts (a sweep of controller.time_scale)
    report.md, report.html, figures/   (harness.report.page)

A `gains = "file.toml"` (a `tune` output, relative to the campaign file) sets
each run's controller gains first, before every other override; it must cover
every problem and controller of the campaign.

Each run is simulated in a worker process (harness.studies.worker, on a
harness.studies.backends backend), which returns the bytes of the run's files;
the client writes them into runs/.../<c>.tmp-<random>/ and renames that to the
final name, so a run folder is complete or absent. --resume runs the runs
that are missing or ended in "error", --retry-failed also the "failed" ones
(harness.studies.results.STATUSES). Results are independent of the backend:
the worker does the same thing everywhere, from the FMU bytes it was sent.
"""

import copy
import hashlib
import itertools
import json
import math
import re
import tomllib
import zlib
from pathlib import Path

import numpy as np

from ..core import kpis as kpi_mod
from ..core import scenario as scn
from ..core import model_info, series, thesis

BUILTIN_DIR = Path(__file__).resolve().parents[1] / "campaigns"
FORMAT = 1
RUN_FILES = ("scenario.toml", "timeseries.csv", "kpis.json", series.ENVELOPE_FILE, "reference.csv")
_NAME = re.compile(r"^[A-Za-z0-9_.+-]+$")
TOP_KEYS = {"name", "description", "base", "problem", "problems", "variants", "variant", "gains",
            "controllers", "controller", "set", "store_decimation", "sweep", "monte_carlo"}
STAT_COLUMNS = ("n", "mean", "std", "p5", "p50", "p95")


class CampaignError(ValueError):
    """The campaign definition or its output folder is unusable (one-line message)."""


# --- definitions -----------------------------------------------------------------

def builtin_names():
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


def _safe(text):
    out = re.sub(r"[^A-Za-z0-9_.+=-]", "_", str(text))
    return out or "_"


def _fmt_axis(value):
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _check_sets(sets, where):
    if not isinstance(sets, list) or not all(isinstance(s, str) for s in sets):
        raise CampaignError("%s: set must be a list of 'section.key=value' strings" % where)
    for s in sets:
        try:
            section, key, _ = scn.parse_set(s)
        except scn.ScenarioError as exc:
            raise CampaignError("%s: %s" % (where, exc)) from None
        if section not in scn.SECTIONS:
            raise CampaignError("%s: --set %s: unknown section %r (sections: %s)"
                                % (where, s, section, ", ".join(scn.SECTIONS)))
    return list(sets)


def _check_key(key, where):
    if not isinstance(key, str) or "." not in key:
        raise CampaignError("%s: key must be 'section.key', got %r" % (where, key))
    section = key.split(".", 1)[0]
    if section not in scn.SECTIONS:
        raise CampaignError("%s: unknown section %r in key %r (sections: %s)"
                            % (where, section, key, ", ".join(scn.SECTIONS)))
    return key


def _name(value, where):
    if not isinstance(value, str) or not _NAME.match(value):
        raise CampaignError("%s: %r is not a valid name (letters, digits, _ . + -)" % (where, value))
    return value


def read_definition(source):
    """(raw TOML dict, base_dir, origin) of a built-in name or a campaign file."""
    text = str(source)
    path = Path(text)
    if not path.is_file():
        builtin = BUILTIN_DIR / (text + ".toml")
        if "/" in text or not builtin.is_file():
            raise CampaignError("no campaign %r: not a file, nor a built-in campaign (%s)"
                                % (text, ", ".join(builtin_names())))
        path = builtin
    try:
        raw = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise CampaignError("cannot read campaign %s: %s" % (path, exc)) from None
    except tomllib.TOMLDecodeError as exc:
        raise CampaignError("%s is not valid TOML: %s" % (path, exc)) from None
    origin = ("builtin:" + path.stem) if path.parent == BUILTIN_DIR else str(path.resolve())
    return raw, path.resolve().parent, origin, path.stem


def normalize(raw, base_dir, default_name="campaign"):
    """Check a campaign definition dict; returns the normalized spec (JSON-able)."""
    if not isinstance(raw, dict):
        raise CampaignError("a campaign is a TOML table")
    unknown = sorted(set(raw) - TOP_KEYS)
    if unknown:
        raise CampaignError("unknown campaign key(s) %s (keys: %s)" % (", ".join(unknown), ", ".join(sorted(TOP_KEYS))))
    spec = {"name": _name(raw.get("name", default_name), "name"),
            "description": str(raw.get("description", "")),
            "dir": str(Path(base_dir).resolve())}  # the campaign file's folder: its relative paths
    base = raw.get("base")
    if base is None:
        spec["base"] = None
        if "problem" in raw:
            raise CampaignError("'problem' labels a file base; for the thesis matrix use problems = [...]")
        problems = raw.get("problems", list(thesis.PROBLEMS))
        if not isinstance(problems, list) or not problems:
            raise CampaignError("problems must be a non-empty list")
        for p in problems:
            if p not in thesis.PROBLEMS:
                raise CampaignError("problem %r is not one of %s" % (p, ", ".join(thesis.PROBLEMS)))
    else:
        if not isinstance(base, str):
            raise CampaignError("base must be a scenario file name")
        if "problems" in raw:
            raise CampaignError("with a file base, name its problem with problem = \"...\", not problems")
        path = (Path(base_dir) / base).resolve()
        try:
            sc, sc_dir = scn.load(path)
        except scn.ScenarioError as exc:
            raise CampaignError("base: %s" % exc) from None
        spec["base"] = {"file": str(path), "dir": str(sc_dir), "scenario": sc}
        problems = [_name(raw.get("problem", path.stem), "problem")]
    spec["problems"] = list(problems)

    thesis_base = base is None
    custom_v = raw.get("variant", {})
    custom_c = raw.get("controller", {})
    for what, table in (("variant", custom_v), ("controller", custom_c)):
        if not isinstance(table, dict) or not all(isinstance(v, dict) for v in table.values()):
            raise CampaignError("[%s.NAME] tables define custom %ss" % (what, what))
    spec["variants"] = _axis_entries("variant", raw.get("variants"), custom_v, thesis_base,
                                     thesis.VARIANTS, "ideal", ["base"])
    base_type = None if thesis_base else (spec["base"]["scenario"].get("controller") or {}).get("type", "controller")
    spec["controllers"] = _axis_entries("controller", raw.get("controllers"), custom_c, thesis_base,
                                        thesis.CONTROLLERS, None, [str(base_type)])
    spec["set"] = _check_sets(raw.get("set", []), "set")
    dec = raw.get("store_decimation", 1)
    if isinstance(dec, bool) or not isinstance(dec, int) or dec < 1:
        raise CampaignError("store_decimation = %r must be a positive integer" % (dec,))
    spec["store_decimation"] = dec
    gains_file = raw.get("gains")
    if gains_file is not None and (not isinstance(gains_file, str) or not gains_file):
        raise CampaignError("gains = %r must be the name of a gains file (a `tune` output)" % (gains_file,))
    spec["gains"] = None if gains_file is None else str((Path(base_dir) / gains_file).resolve())

    sweeps = raw.get("sweep", [])
    if not isinstance(sweeps, list):
        raise CampaignError("[[sweep]] entries must be tables")
    spec["sweeps"] = []
    for i, sw in enumerate(sweeps):
        where = "sweep %d" % (i + 1)
        if not isinstance(sw, dict) or set(sw) - {"key", "values", "name"}:
            raise CampaignError("%s: keys are key, values, name" % where)
        key = _check_key(sw.get("key"), where)
        values = sw.get("values")
        if not isinstance(values, list) or not values:
            raise CampaignError("%s: values must be a non-empty list" % where)
        spec["sweeps"].append({"name": _name(sw.get("name", key), where), "key": key, "values": values})

    mc = raw.get("monte_carlo")
    spec["monte_carlo"] = None
    if mc is not None:
        if not isinstance(mc, dict) or set(mc) - {"samples", "seed", "draw"}:
            raise CampaignError("[monte_carlo] keys are samples, seed, draw")
        n = mc.get("samples")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise CampaignError("monte_carlo.samples = %r must be a positive integer" % (n,))
        seed = mc.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise CampaignError("monte_carlo.seed = %r must be a non-negative integer" % (seed,))
        draws = []
        for i, d in enumerate(mc.get("draw", [])):
            draws.append(_draw_spec(d, "monte_carlo.draw %d" % (i + 1)))
        spec["monte_carlo"] = {"samples": n, "seed": seed, "draws": draws}
    names = ["problem", "variant", "controller"] + [s["name"] for s in spec["sweeps"]]
    if spec["monte_carlo"]:
        names += ["sample"] + [d["name"] for d in spec["monte_carlo"]["draws"]]
    if len(set(names)) != len(names):
        raise CampaignError("axis names must be unique: %s" % ", ".join(names))
    return spec


def _axis_entries(what, listed, custom, thesis_base, builtin, default_from, file_default):
    if listed is None:
        listed = list(custom) if custom else (list(builtin) if thesis_base else file_default)
    if not isinstance(listed, list) or not listed:
        raise CampaignError("%ss must be a non-empty list" % what)
    if len(set(listed)) != len(listed):
        raise CampaignError("%ss: %s listed twice" % (what, ", ".join(sorted({v for v in listed if listed.count(v) > 1}))))
    unused = sorted(set(custom) - set(listed))
    if unused:
        raise CampaignError("[%s.%s] is defined but not listed in %ss" % (what, unused[0], what))
    out = []
    for name in listed:
        _name(name, what)
        entry = custom.get(name, {})
        bad = sorted(set(entry) - {"from", "set"})
        if bad:
            raise CampaignError("[%s.%s]: unknown key(s) %s (keys: from, set)" % (what, name, ", ".join(bad)))
        sets = _check_sets(entry.get("set", []), "[%s.%s]" % (what, name))
        if thesis_base:
            if name not in builtin and name not in custom:
                raise CampaignError("%s %r is not a thesis %s (%s): define it with a [%s.%s] table"
                                    % (what, name, what, ", ".join(builtin), what, name))
            src = entry.get("from", name if name in builtin else default_from)
            if src is None:
                raise CampaignError("[%s.%s] needs from = one of %s" % (what, name, ", ".join(builtin)))
            if src not in builtin:
                raise CampaignError("%s %r: from = %r is not one of %s" % (what, name, src, ", ".join(builtin)))
        else:
            if "from" in entry:
                raise CampaignError("[%s.%s]: 'from' names a thesis %s; with a file base use set only"
                                    % (what, name, what))
            if name not in custom and name not in file_default:
                raise CampaignError("%s %r is not defined: add a [%s.%s] table" % (what, name, what, name))
            src = None
        out.append({"name": name, "from": src, "set": sets})
    return out


def _draw_spec(d, where):
    if not isinstance(d, dict):
        raise CampaignError("%s must be a table" % where)
    dist = d.get("dist")
    allowed = {"uniform": {"low", "high", "spread"}, "normal": {"mean", "std", "rel_std", "min", "max"},
               "seed": set()}
    if dist not in allowed:
        raise CampaignError("%s: dist = %r is not one of uniform, normal, seed" % (where, dist))
    bad = sorted(set(d) - {"key", "dist", "name"} - allowed[dist])
    if bad:
        raise CampaignError("%s: unknown key(s) %s for dist %s (allowed: %s)"
                            % (where, ", ".join(bad), dist, ", ".join(sorted(allowed[dist]))))
    key = _check_key(d.get("key"), where)
    out = {"name": _name(d.get("name", key), where), "key": key, "dist": dist}
    for k in allowed[dist]:
        if k in d:
            v = d[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise CampaignError("%s: %s = %r must be a finite number" % (where, k, v))
            out[k] = float(v)
    if dist == "uniform":
        if ("spread" in out) == ("low" in out or "high" in out):
            raise CampaignError("%s: give either spread or low and high" % where)
        if "spread" not in out and not ("low" in out and "high" in out and out["low"] <= out["high"]):
            raise CampaignError("%s: need low <= high" % where)
        if out.get("spread", 0.0) < 0:
            raise CampaignError("%s: spread must not be negative" % where)
    if dist == "normal":
        if ("std" in out) == ("rel_std" in out):
            raise CampaignError("%s: give either std or rel_std" % where)
        if out.get("std", out.get("rel_std", 0.0)) < 0:
            raise CampaignError("%s: a standard deviation must not be negative" % where)
    return out


def _variates(draw, seed, n):
    rng = np.random.Generator(np.random.PCG64([seed, zlib.crc32(draw["key"].encode())]))
    if draw["dist"] == "uniform":
        return rng.random(n)
    if draw["dist"] == "normal":
        return rng.standard_normal(n)
    return rng.integers(0, 2 ** 31 - 1, n)


def _draw_value(draw, variate, nominal):
    dist = draw["dist"]
    if dist == "seed":
        return int(variate)
    if dist == "uniform":
        if "spread" in draw:
            return float(nominal * (1.0 + draw["spread"] * (2.0 * variate - 1.0)))
        return float(draw["low"] + (draw["high"] - draw["low"]) * variate)
    mean = draw.get("mean", nominal)
    std = draw["std"] if "std" in draw else draw["rel_std"] * abs(nominal)
    value = float(mean + std * variate)
    if "min" in draw:
        value = max(value, draw["min"])
    if "max" in draw:
        value = min(value, draw["max"])
    return value


# --- expansion into runs ---------------------------------------------------------------

def _check_values(raw, base_dir, where):
    """Refuse a run whose scenario holds a malformed value, with `harness run`'s own checker.

    So a bad value in a set, a sweep or a draw stops the campaign before any run starts.
    A parameter the run's FMU does not have fails only that run, as it always did: a
    sweep may cover controllers that lack its key. Returns the (plant, controller) FMU paths.
    """
    from ..core.run import RunError, resolve_scenario

    try:
        return resolve_scenario(raw, base_dir, unknown_parameters=False)[1:]
    except (scn.ScenarioError, RunError) as exc:
        raise CampaignError("%s: %s" % (where, exc)) from None


class Campaign:
    """A normalized campaign: its spec, its runs (tasks) and the files they need."""

    def __init__(self, spec, origin="", cli_sets=()):
        self.spec = spec
        self.origin = origin
        self.cli_sets = scn.anchor_paths(_check_sets(list(cli_sets), "--set"), Path.cwd())
        self.gains = self._read_gains()
        self.blobs = {}      # sha256 -> bytes of every file a run needs (FMUs, reference tables)
        self._sha_of = {}
        self.tasks = self._expand()
        self.axes = ["problem", "variant", "controller"] + [s["name"] for s in spec["sweeps"]]
        if spec["monte_carlo"]:
            self.axes += ["sample"] + [d["name"] for d in spec["monte_carlo"]["draws"]]
        h = hashlib.sha256()
        h.update(json.dumps({"format": FORMAT, "store_decimation": spec["store_decimation"],
                             "runs": [(t["id"], t["scenario"], t["files"]) for t in self.tasks]},
                            sort_keys=True).encode())
        self.fingerprint = h.hexdigest()

    @property
    def name(self):
        return self.spec["name"]

    def _file(self, path, name):
        path = str(Path(path).resolve())
        if path not in self._sha_of:  # each file read once: the campaign runs this snapshot of it
            data = Path(path).read_bytes()
            sha = hashlib.sha256(data).hexdigest()
            self._sha_of[path] = sha
            self.blobs[sha] = data
        return name, self._sha_of[path]

    def _expand(self):
        spec = self.spec
        sweeps = spec["sweeps"]
        mc = spec["monte_carlo"]
        samples = range(mc["samples"]) if mc else [None]
        variates = {d["key"]: _variates(d, mc["seed"], mc["samples"]) for d in mc["draws"]} if mc else {}
        defaults_cache = {}
        tasks = []
        for problem in spec["problems"]:
            for variant in spec["variants"]:
                for ctrl in spec["controllers"]:
                    for combo in itertools.product(*[range(len(s["values"])) for s in sweeps]):
                        for sample in samples:
                            tasks.append(self._task(problem, variant, ctrl, combo, sample, variates,
                                                    defaults_cache))
        return tasks

    def _read_gains(self):
        """{(problem, controller): {gain: value}} of the campaign's gains file; {} without one.

        Every table must name a problem and a controller of the campaign, and every
        (problem, controller) of the campaign must have one (by its name, or the
        thesis controller it is made `from`): a tuned study does not mix in other gains.
        """
        from ..core import gains as gains_mod

        path = self.spec.get("gains")
        if not path:
            return {}
        try:
            data = gains_mod.read(path)
        except gains_mod.GainsError as exc:
            raise CampaignError(str(exc)) from None
        names = [c["name"] for c in self.spec["controllers"]]
        out = {}
        for problem, table in data.items():
            if problem not in self.spec["problems"]:
                raise CampaignError("gains file %s: [%s] is not a problem of this campaign (%s)"
                                    % (path, problem, ", ".join(self.spec["problems"])))
            for controller, entry in table.items():
                known = names + [c["from"] for c in self.spec["controllers"] if c["from"]]
                if controller not in known:
                    raise CampaignError("gains file %s: [%s.%s] is not a controller of this campaign (%s)"
                                        % (path, problem, controller, ", ".join(names)))
                status = entry.get("status", "ok")
                if status != "ok":
                    raise CampaignError("gains file %s: [%s.%s] was not tuned (status = %r)"
                                        % (path, problem, controller, status))
                out[(problem, controller)] = gains_mod.gains_of(entry)
        for problem in self.spec["problems"]:
            for c in self.spec["controllers"]:
                if (problem, c["name"]) not in out and (problem, c["from"]) not in out:
                    raise CampaignError("gains file %s has no [%s.%s]: tune it (python -m harness tune %s) or "
                                        "leave it out of the campaign" % (path, problem, c["name"], problem))
        return out

    def _gain_sets(self, problem, ctrl):
        """--set assignments of a run's tuned gains (none without a gains file)."""
        entry = self.gains.get((problem, ctrl["name"]), self.gains.get((problem, ctrl["from"])))
        if entry is None:
            return []
        return [scn.setting("controller." + k, v) for k, v in entry.items()]

    def _check_gain_names(self, problem, ctrl, path):
        """A gains file's gain the controller FMU lacks: CampaignError."""
        entry = self.gains.get((problem, ctrl["name"]), self.gains.get((problem, ctrl["from"])))
        if entry:
            declared = model_info.parameters(path)
            for k in entry:
                if k not in declared:
                    raise CampaignError("gains file %s: [%s.%s] %s: %s has no parameter %r (parameters: %s)"
                                        % (self.spec["gains"], problem, ctrl["name"], k, Path(path).name, k,
                                           ", ".join(sorted(declared))))

    def _task(self, problem, variant, ctrl, combo, sample, variates, defaults_cache):
        spec = self.spec
        if spec["base"] is None:
            raw = thesis.scenario(problem, variant["from"], ctrl["from"])
            base_dir = Path.cwd()
            plain = (variant["from"] == variant["name"] and ctrl["from"] == ctrl["name"]
                     and not variant["set"] and not ctrl["set"] and not spec["sweeps"] and not spec["monte_carlo"])
        else:
            raw = copy.deepcopy(spec["base"]["scenario"])
            base_dir = Path(spec["base"]["dir"])
            plain = False
        axes = {"problem": problem, "variant": variant["name"], "controller": ctrl["name"]}
        # A controller is its thesis type and its set; the gains file's gains were tuned for that
        # controller, and every set after them overrides them.
        # Paths in the campaign file are relative to it; those of --set were anchored at the cwd.
        tuned = self._gain_sets(problem, ctrl)
        plain = plain and not tuned
        sets = (scn.anchor_paths(ctrl["set"], spec["dir"]) + tuned
                + scn.anchor_paths(variant["set"] + spec["set"], spec["dir"]) + self.cli_sets)
        extra = []
        for sw, i in zip(spec["sweeps"], combo):
            value = sw["values"][i]
            axes[sw["name"]] = value
            # one line that parses back to the value (an inline table too), so a malformed
            # sweep value reaches the run's check as it was written
            sets.append(scn.setting(sw["key"], value))
            extra.append("%s=%s" % (_safe(sw["name"]), _safe(_fmt_axis(value))))
        rid = "%s/%s/%s" % (problem, variant["name"], ctrl["name"])
        where = "run %s" % (rid + ("/" + ",".join(extra) if extra else ""))
        try:
            raw = scn.apply_sets(raw, sets)
        except scn.ScenarioError as exc:
            raise CampaignError("%s: %s" % (where, exc)) from None
        # Every value checked before any run starts; this also finds the run's FMUs.
        fmus = dict(zip(("plant", "controller"), _check_values(raw, base_dir, where)))
        self._check_gain_names(problem, ctrl, fmus["controller"])
        for section in fmus:
            raw.setdefault(section, {})
        if sample is not None:
            mc = spec["monte_carlo"]
            axes["sample"] = sample
            draw_sets = []
            for d in mc["draws"]:
                section, key = d["key"].split(".", 1)
                nominal = (raw.get(section) or {}).get(key)
                if nominal is None and section in fmus:
                    path = fmus[section]
                    if path not in defaults_cache:
                        from ..core.run import _fmu_defaults
                        defaults_cache[path] = _fmu_defaults(path)
                    nominal = defaults_cache[path].get(key)
                if d["dist"] != "seed" and "low" not in d and not ("mean" in d and "std" in d):
                    if isinstance(nominal, bool) or not isinstance(nominal, (int, float)):
                        raise CampaignError("%s: draw %s needs a numeric nominal value, the scenario has %r"
                                            % (where, d["key"], nominal))
                value = _draw_value(d, variates[d["key"]][sample], nominal)
                axes[d["name"]] = value
                draw_sets.append(scn.setting(d["key"], value))
            extra.append("sample=%04d" % sample)
            where = "run %s/%s" % (rid, ",".join(extra))
            try:
                raw = scn.apply_sets(raw, draw_sets)
            except scn.ScenarioError as exc:
                raise CampaignError("%s: %s" % (where, exc)) from None
            _check_values(raw, base_dir, where)  # the drawn values too
        if extra:
            rid += "/" + ",".join(extra)
        if not plain:
            raw["name"] = "%s/%s" % (spec["name"], rid)
        files = {}
        for section, path in fmus.items():
            name, sha = self._file(path, Path(path).name)
            raw[section]["fmu"] = name
            files[name] = sha
        ref = raw.get("reference") or {}
        if ref.get("type") == "csv" and isinstance(ref.get("path"), str):
            p = Path(ref["path"])
            p = p if p.is_absolute() else base_dir / p
            if not p.is_file():
                raise CampaignError("%s: reference table %s not found" % (where, p))
            name, sha = self._file(p, "reference-%s.csv" % hashlib.sha256(p.read_bytes()).hexdigest()[:16])
            raw["reference"] = dict(ref, path=name)
            files[name] = sha
        sim = dict(scn.SIMULATION, **(raw.get("simulation") or {}))
        try:
            steps = scn.n_steps({k: float(sim[k]) for k in ("start", "stop", "step")})
        except (TypeError, ValueError, ZeroDivisionError):
            steps = 0
        return {"id": rid, "axes": axes, "scenario": raw, "files": files, "steps": steps,
                "store_decimation": spec["store_decimation"]}

    def meta(self):
        return {"format": FORMAT, "name": self.name, "description": self.spec["description"],
                "origin": self.origin, "fingerprint": self.fingerprint, "axes": self.axes,
                "kpis": list(kpi_mod.NAMES), "store_decimation": self.spec["store_decimation"],
                "cli_sets": self.cli_sets,
                "spec": {k: v for k, v in self.spec.items() if k != "base"},
                "base": None if self.spec["base"] is None else self.spec["base"]["file"],
                "gains": self.spec.get("gains"),
                "runs": [{"id": t["id"], "axes": t["axes"], "steps": t["steps"]} for t in self.tasks]}


def load(source, sets=(), gains=None):
    """The Campaign of a built-in name or a campaign file, with extra --set overrides.

    gains: a gains file (relative to the current folder) replacing the campaign's own.
    """
    raw, base_dir, origin, stem = read_definition(source)
    spec = normalize(raw, base_dir, stem)
    if gains is not None:
        spec["gains"] = str(Path(gains).resolve())
    return Campaign(spec, origin, sets)
