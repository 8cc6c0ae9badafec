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

The order of overrides on a run: its variant's `set`, its controller's
`set`, the campaign's `set` (then --set of the command line), the sweep
values, the Monte Carlo draws. A draw's nominal is the value the run's
scenario has after the others (for plant and controller parameters not in
the scenario, the FMU's start value). Each draw has its own random stream
(PCG64 seeded with [seed, crc32(key)]), and sample i uses the same standard
variate for every controller and variant (common random numbers).

Layout of DIR:
    campaign.json           the definition as resolved: axes, runs, fingerprint
    runs/<problem>/<variant>/<controller>[/<extra axes>]/
                            scenario.toml, timeseries.csv (decimated), kpis.json
                            (from every sample), envelope.csv (harness.series)
    summary.csv, summary.json   one row per run: axes, status, reason, KPIs
    summary_mc.csv          Monte Carlo statistics (if the campaign has samples)
    failures.json           runs lost to the infrastructure (a worker that kept dying)
    report.md, report.html, figures/   (harness.report)

Each run is simulated in a worker process (harness.backends), which returns
the bytes of the run's files; the client writes them into
runs/.../<c>.tmp-<random>/ and renames that to the final name, so a run
folder is complete or absent. --resume skips runs whose folder holds a
kpis.json. Results are independent of the backend: the worker does the same
thing everywhere, from the FMU bytes it was sent.
"""

import copy
import fcntl
import hashlib
import itertools
import json
import math
import os
import re
import secrets
import shutil
import socket
import sys
import tempfile
import threading
import time
import tomllib
import zlib
from pathlib import Path

import numpy as np

from . import kpis as kpi_mod
from . import scenario as scn
from . import series, thesis

BUILTIN_DIR = Path(__file__).resolve().parent / "campaigns"
FORMAT = 1
RUN_FILES = ("scenario.toml", "timeseries.csv", "kpis.json", series.ENVELOPE_FILE, "reference.csv")
_NAME = re.compile(r"^[A-Za-z0-9_.+-]+$")
TOP_KEYS = {"name", "description", "base", "problem", "problems", "variants", "variant",
            "controllers", "controller", "set", "store_decimation", "sweep", "monte_carlo"}
STAT_COLUMNS = ("n", "mean", "std", "p5", "p50", "p95")


class CampaignError(ValueError):
    """The campaign definition or its output folder is unusable (one-line message)."""


# --- definitions -----------------------------------------------------------------

def builtin_names():
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


def _toml_value(value):
    import tomli_w

    return tomli_w.dumps({"v": value}).strip()[len("v = "):]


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
            "description": str(raw.get("description", ""))}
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

class Campaign:
    """A normalized campaign: its spec, its runs (tasks) and the files they need."""

    def __init__(self, spec, origin="", cli_sets=()):
        self.spec = spec
        self.origin = origin
        self.cli_sets = _check_sets(list(cli_sets), "--set")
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
        sets = variant["set"] + ctrl["set"] + spec["set"] + self.cli_sets
        extra = []
        for sw, i in zip(spec["sweeps"], combo):
            value = sw["values"][i]
            axes[sw["name"]] = value
            sets.append("%s=%s" % (sw["key"], _toml_value(value)))
            extra.append("%s=%s" % (_safe(sw["name"]), _safe(_fmt_axis(value))))
        rid = "%s/%s/%s" % (problem, variant["name"], ctrl["name"])
        where = "run %s" % rid
        try:
            raw = scn.apply_sets(raw, sets)
        except scn.ScenarioError as exc:
            raise CampaignError("%s: %s" % (where, exc)) from None
        fmus = {}
        for section in ("plant", "controller"):
            table = raw.setdefault(section, {})
            name = table.get("fmu", scn.PLANT_FMU if section == "plant"
                             else scn.CONTROLLER_FMUS.get(table.get("type"), ""))
            if not name:
                raise CampaignError("%s: [controller] type = %r is not one of %s"
                                    % (where, table.get("type"), ", ".join(scn.CONTROLLER_FMUS)))
            try:
                fmus[section] = scn.find_fmu(name, base_dir)
            except scn.ScenarioError as exc:
                raise CampaignError("%s: %s" % (where, exc)) from None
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
                        from .run import _fmu_defaults
                        defaults_cache[path] = _fmu_defaults(path)
                    nominal = defaults_cache[path].get(key)
                if d["dist"] != "seed" and "low" not in d and not ("mean" in d and "std" in d):
                    if isinstance(nominal, bool) or not isinstance(nominal, (int, float)):
                        raise CampaignError("%s: draw %s needs a numeric nominal value, the scenario has %r"
                                            % (where, d["key"], nominal))
                value = _draw_value(d, variates[d["key"]][sample], nominal)
                axes[d["name"]] = value
                draw_sets.append("%s=%s" % (d["key"], _toml_value(value)))
            extra.append("sample=%04d" % sample)
            try:
                raw = scn.apply_sets(raw, draw_sets)
            except scn.ScenarioError as exc:
                raise CampaignError("%s: %s" % (where, exc)) from None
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
                "runs": [{"id": t["id"], "axes": t["axes"], "steps": t["steps"]} for t in self.tasks]}


def load(source, sets=()):
    """The Campaign of a built-in name or a campaign file, with extra --set overrides."""
    raw, base_dir, origin, stem = read_definition(source)
    return Campaign(normalize(raw, base_dir, stem), origin, sets)


# --- the worker side ---------------------------------------------------------------------

_LOCK = threading.Lock()   # one run at a time per process (FMUs share the interpreter)
_STAGE = {}


def use_work_dir(path):
    """In a local pool worker: stage files (and FMU extractions, via tempfile) under the campaign's
    DIR/.work-*/ folder, which the client removes at the end (or at the next start, after a kill)."""
    _STAGE["parent"] = str(path)
    tempfile.tempdir = str(path)


def _stage_dir():
    if "root" not in _STAGE:
        root = Path(tempfile.mkdtemp(prefix="armcosim-campaign-%d-" % os.getpid(), dir=_STAGE.get("parent")))
        _STAGE["root"] = root
        import atexit
        atexit.register(shutil.rmtree, root, True)
    return _STAGE["root"]


def _stage_files(files, payloads):
    """A folder holding the task's files under their names (once per process and file set)."""
    key = hashlib.sha256(json.dumps(sorted(files.items())).encode()).hexdigest()[:16]
    folder = _stage_dir() / key
    if not folder.is_dir():
        part = Path(tempfile.mkdtemp(prefix=".part-", dir=_stage_dir()))
        for name, sha in files.items():
            payload = payloads[sha]
            data = Path(payload[1]).read_bytes() if isinstance(payload, tuple) else payload
            if hashlib.sha256(data).hexdigest() != sha:
                raise RuntimeError("file %s changed since the campaign started (sha256 mismatch)" % name)
            (part / name).write_bytes(data)
        part.rename(folder)
    return folder


def _crash_hook(task_id):
    """Test hook: ARMCOSIM_CRASH_ONCE=<run id>=<marker file> kills this process once, mid-task."""
    spec = os.environ.get("ARMCOSIM_CRASH_ONCE", "")
    rid, _, marker = spec.rpartition("=")
    if rid == task_id and marker and not os.path.exists(marker):
        Path(marker).write_text("%s:%d\n" % (socket.gethostname(), os.getpid()))
        os._exit(17)


def _failed_report(name, reason):
    return {"status": "failed", "reason": reason, "failed_at": None, "name": name, "steps": 0,
            "kpis": {k: None for k in kpi_mod.NAMES}, "singular_fraction": None}


def run_task(task, payloads):
    """Simulate one run; returns {"id", "files": {name: bytes}, "status", "reason", ...}.

    payloads maps each needed file's sha256 to its bytes, or to ("path", path)
    on a machine that shares the client's file system. Never raises for a bad
    or failing run: that is a result with status "failed".
    """
    with _LOCK:
        return _run_task(task, payloads)


def _run_task(task, payloads):
    from . import run, signals

    _crash_hook(task["id"])
    wall = time.perf_counter()
    sc = task["scenario"]
    name = sc.get("name", "")
    out = Path(tempfile.mkdtemp(prefix="run-", dir=_stage_dir()))
    scenario_file = None
    captured = []
    try:
        try:
            folder = _stage_files(task["files"], payloads)
            scenario_file = folder / ("scenario-%s.toml" % secrets.token_hex(8))
            scenario_file.write_text(scn.dump(sc))
            prepared = run.Prepared(scenario_file)
        except (scn.ScenarioError, run.RunError, signals.SignalError) as exc:
            report = _failed_report(name, str(exc))
            (out / "scenario.toml").write_text(scn.dump(sc))
            (out / "kpis.json").write_text(json.dumps(report, indent=2) + "\n")
        else:
            # run.execute computes the KPIs from every sample; keep its full-rate table for envelope.csv
            report = run.execute(prepared, out, store_decimation=task["store_decimation"],
                                 on_table=captured.append)
            report.pop("wall_time_s", None)
            if captured and len(captured[0]["time"]):
                (out / series.ENVELOPE_FILE).write_text(series.envelope_csv(series.envelope(captured[0])))
    except Exception as exc:  # any other failure of one run is that run's result, not the campaign's
        report = _failed_report(name, "%s: %s" % (type(exc).__name__, exc))
        (out / "kpis.json").write_text(json.dumps(report, indent=2) + "\n")
        if not (out / "scenario.toml").is_file():
            (out / "scenario.toml").write_text(scn.dump(sc))
    finally:
        if scenario_file is not None and scenario_file.exists():
            scenario_file.unlink()
        captured.clear()
    files = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file() and not p.name.startswith(".")}
    shutil.rmtree(out, ignore_errors=True)
    return {"id": task["id"], "files": files, "status": report.get("status"), "reason": report.get("reason", ""),
            "failed_at": report.get("failed_at"), "wall_time_s": time.perf_counter() - wall,
            "worker": "%s:%d" % (socket.gethostname(), os.getpid())}


# --- the client side ---------------------------------------------------------------------

def _write_json(path, obj):
    tmp = path.with_name("." + path.name + ".tmp-" + secrets.token_hex(4))
    tmp.write_text(json.dumps(obj, indent=2, allow_nan=False) + "\n")
    os.replace(tmp, path)


def _write_text(path, text):
    tmp = path.with_name("." + path.name + ".tmp-" + secrets.token_hex(4))
    tmp.write_text(text)
    os.replace(tmp, path)


def run_dir(out_dir, run_id):
    return Path(out_dir) / "runs" / run_id


def is_complete(out_dir, run_id):
    return (run_dir(out_dir, run_id) / "kpis.json").is_file()


def write_run(out_dir, run_id, files):
    """Write a run's files atomically: a temp folder renamed to the final name. False if already there."""
    final = run_dir(out_dir, run_id)
    if (final / "kpis.json").is_file():
        return False
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(final.name + ".tmp-" + secrets.token_hex(6))
    tmp.mkdir()
    for name, data in files.items():
        if "/" in name or name.startswith("."):
            continue
        (tmp / name).write_bytes(data)
    if "kpis.json" not in files:
        shutil.rmtree(tmp)
        raise RuntimeError("run %s returned no kpis.json" % run_id)
    if final.exists():  # a folder without kpis.json (incomplete, or holding runs of extra axes): merge
        for p in sorted(tmp.iterdir(), key=lambda p: p.name == "kpis.json"):
            os.replace(p, final / p.name)  # kpis.json last: complete only once every file is in
        tmp.rmdir()
    else:
        os.rename(tmp, final)
    return True


def _clean_partials(out_dir):
    for p in Path(out_dir).glob(".work-*"):  # a killed campaign's scratch (we hold DIR's lock)
        shutil.rmtree(p, ignore_errors=True)
    runs = Path(out_dir) / "runs"
    if runs.is_dir():
        for p in sorted(runs.rglob("*.tmp-*")):
            if p.is_dir():
                shutil.rmtree(p, ignore_errors=True)


class _DirLock:
    """An exclusive flock on DIR/.lock for the campaign's life (released by the kernel on any exit)."""

    def __init__(self, out_dir):
        self.path = Path(out_dir) / ".lock"

    def __enter__(self):
        self.f = open(self.path, "a+")
        try:
            fcntl.flock(self.f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.f.close()
            raise CampaignError("%s is in use by another campaign" % self.path.parent) from None
        return self

    def __exit__(self, *exc):
        fcntl.flock(self.f, fcntl.LOCK_UN)
        self.f.close()


class Progress:
    """Runs done / failed and time left: a tqdm bar on a terminal, one line per run otherwise.

    Time left is estimated from co-simulation steps, not runs (a tracking run is 7.5 regulation runs).
    """

    def __init__(self, total_runs, total_steps, enabled=True, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.total_runs, self.total_steps = total_runs, max(total_steps, 1)
        self.done = self.failed = self.steps = 0
        self.t0 = time.perf_counter()
        self.bar = None
        if enabled and total_runs and getattr(self.stream, "isatty", lambda: False)():
            from tqdm import tqdm
            self.bar = tqdm(total=self.total_steps, unit="step", unit_scale=True, file=self.stream,
                            desc="runs 0/%d" % total_runs, dynamic_ncols=True, smoothing=0.1,
                            bar_format="{desc} |{bar}| {percentage:3.0f}% [{elapsed}<{remaining}, {rate_fmt}]")

    def update(self, run_id, status, steps, reason=""):
        self.done += 1
        self.failed += status != "ok"
        self.steps += steps
        if not self.enabled:
            return
        desc = "runs %d/%d, %d failed" % (self.done, self.total_runs, self.failed)
        if self.bar is not None:
            self.bar.set_description_str(desc, refresh=False)
            self.bar.update(steps)
            if status != "ok":
                self.bar.write("FAILED %s: %s" % (run_id, reason))
        else:
            elapsed = time.perf_counter() - self.t0
            left = elapsed * (self.total_steps - self.steps) / max(self.steps, 1)
            line = "[%s] %s %s" % (desc, run_id, status)
            if status != "ok":
                line += ": " + reason
            print("%s; %.0f s elapsed, about %.0f s left" % (line, elapsed, left), file=self.stream, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _order_longest_first(tasks):
    return sorted(tasks, key=lambda t: -t["steps"])  # stable: equal lengths keep campaign order


def run_campaign(campaign, out_dir, jobs=None, scheduler=None, resume=False, progress=True,
                 make_report=True, log=None):
    """Run every missing run of the campaign into out_dir; returns a dict of counts and times."""
    from . import backends

    log = log or (lambda msg: print(msg, file=sys.stderr))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    with _DirLock(out):
        meta_path = out / "campaign.json"
        if meta_path.is_file():
            old = json.loads(meta_path.read_text())
            if old.get("fingerprint") != campaign.fingerprint:
                raise CampaignError("%s holds another campaign (%s; its definition, overrides or FMUs differ): "
                                    "use another --out" % (out, old.get("name")))
        have = [t for t in campaign.tasks if is_complete(out, t["id"])]
        if have and not resume:
            raise CampaignError("%s already holds %d run(s) of this campaign: pass --resume to complete it, "
                                "or use another --out" % (out, len(have)))
        if not meta_path.is_file() and (out / "runs").is_dir() and any((out / "runs").iterdir()):
            raise CampaignError("%s/runs holds runs of no known campaign: use another --out" % out)
        _write_json(meta_path, campaign.meta())
        _clean_partials(out)
        failures_path = out / "failures.json"
        failures = json.loads(failures_path.read_text()) if failures_path.is_file() else {}
        todo = [t for t in campaign.tasks if not is_complete(out, t["id"])]
        for t in todo:
            failures.pop(t["id"], None)
        if resume and have:
            log("resuming: %d of %d runs already done, %d to run" % (len(have), len(campaign.tasks), len(todo)))
        backend = backends.make(jobs=jobs, scheduler=scheduler)
        bar = Progress(len(todo), sum(t["steps"] for t in todo), enabled=progress)
        by_id = {t["id"]: t for t in todo}
        written = set()
        run_walls = []
        t_runs = time.perf_counter()
        try:
            for run_id, result, error in backend.run(_order_longest_first(todo), campaign.blobs, work_dir=out):
                if run_id in written:
                    continue  # a duplicate delivery: the row exists once
                written.add(run_id)
                task = by_id[run_id]
                if error is not None:
                    failures[run_id] = error
                    _write_json(failures_path, failures)
                    bar.update(run_id, "failed", task["steps"], error)
                    continue
                write_run(out, run_id, result["files"])
                run_walls.append(result["wall_time_s"])
                bar.update(run_id, result["status"], task["steps"], result.get("reason", ""))
        finally:
            bar.close()
        runs_wall = time.perf_counter() - t_runs
        if failures or failures_path.is_file():
            _write_json(failures_path, failures)
        summary = write_summary(out)
    report_wall = 0.0
    if make_report:
        from . import report as report_mod
        t_rep = time.perf_counter()
        report_mod.build(out, jobs=jobs)
        report_wall = time.perf_counter() - t_rep
    counts = summary["counts"]
    return dict(counts, ran=len(todo), skipped=len(have), runs_wall_s=runs_wall, report_wall_s=report_wall,
                wall_s=time.perf_counter() - t_start, cpu_s=sum(run_walls), backend=backend.describe())


# --- summary ------------------------------------------------------------------------------------

def read_meta(out_dir):
    """campaign.json of DIR, or one reconstructed from the run folders (runs made by hand)."""
    out = Path(out_dir)
    path = out / "campaign.json"
    if path.is_file():
        return json.loads(path.read_text())
    runs_root = out / "runs"
    if not runs_root.is_dir():
        raise CampaignError("%s is not a campaign folder (no campaign.json, no runs/)" % out)
    order = {n: i for i, n in enumerate(thesis.PROBLEMS + thesis.VARIANTS + thesis.CONTROLLERS)}
    runs = []
    for kp in runs_root.rglob("kpis.json"):
        rel = kp.parent.relative_to(runs_root).parts
        if len(rel) < 3 or any(".tmp-" in part for part in rel):
            continue
        axes = {"problem": rel[0], "variant": rel[1], "controller": rel[2]}
        if len(rel) > 3:
            axes["extra"] = "/".join(rel[3:])
        runs.append({"id": "/".join(rel), "axes": axes, "steps": None})
    runs.sort(key=lambda r: [(order.get(p, 99), p) for p in r["id"].split("/")])
    axes = ["problem", "variant", "controller"] + (["extra"] if any("extra" in r["axes"] for r in runs) else [])
    return {"format": FORMAT, "name": out.name, "description": "runs found in %s" % runs_root,
            "fingerprint": None, "axes": axes, "kpis": list(kpi_mod.NAMES), "runs": runs, "spec": None}


def load_runs(out_dir, meta=None):
    """RunData of every run of the campaign, in campaign order (missing ones with status 'missing')."""
    out = Path(out_dir)
    meta = meta or read_meta(out)
    failures_path = out / "failures.json"
    failures = json.loads(failures_path.read_text()) if failures_path.is_file() else {}
    runs = []
    for r in meta["runs"]:
        d = run_dir(out, r["id"])
        if (d / "kpis.json").is_file():
            runs.append(series.load_run(d, r["id"], r["axes"]))
        elif r["id"] in failures:
            runs.append(series.RunData(r["id"], r["axes"], dict(_failed_report("", failures[r["id"]]),
                                                                 stage="infrastructure")))
        else:
            runs.append(series.RunData(r["id"], r["axes"], {"status": "missing", "reason": "not run",
                                                            "kpis": {}}))
    return runs


def summary_rows(runs, axes):
    rows = []
    for r in runs:
        row = {"run": r.id}
        for a in axes:
            row[a] = r.axes.get(a)
        row["status"] = r.status
        row["reason"] = r.reason or ""
        row["failed_at"] = r.report.get("failed_at")
        row["steps"] = r.report.get("steps")
        row["singular_fraction"] = r.report.get("singular_fraction")
        for k in kpi_mod.NAMES:
            row[k] = r.kpis.get(k)
        rows.append(row)
    return rows


def mc_stats(rows, axes):
    """Per group of every axis but the sample ones: n, mean, std (ddof 1), p5, p50, p95 of each KPI.

    Statistics are over the runs that are ok and have the KPI (a settling
    time that never came is left out and counted in n_missing).
    """
    if "sample" not in axes:
        return []
    group_axes = axes[:axes.index("sample")]
    groups = {}
    for row in rows:
        groups.setdefault(tuple(row[a] for a in group_axes), []).append(row)
    out = []
    for key, members in groups.items():
        ok = [m for m in members if m["status"] == "ok"]
        for k in kpi_mod.NAMES:
            vals = np.array([m[k] for m in ok if m[k] is not None], dtype=float)
            entry = dict(zip(group_axes, key))
            entry.update(kpi=k, runs=len(members), failed=len(members) - len(ok),
                         n=int(vals.size), n_missing=len(ok) - int(vals.size))
            if vals.size:
                p5, p50, p95 = np.percentile(vals, [5, 50, 95])
                entry.update(mean=float(vals.mean()), std=float(vals.std(ddof=1)) if vals.size > 1 else 0.0,
                             p5=float(p5), p50=float(p50), p95=float(p95))
            else:
                entry.update(mean=None, std=None, p5=None, p50=None, p95=None)
            out.append(entry)
    return out


def write_summary(out_dir):
    """summary.csv, summary.json (and summary_mc.csv) from the saved runs; returns the summary dict."""
    out = Path(out_dir)
    meta = read_meta(out)
    runs = load_runs(out, meta)
    axes = meta["axes"]
    rows = summary_rows(runs, axes)
    counts = {"runs": len(rows), "ok": sum(r["status"] == "ok" for r in rows),
              "failed": sum(r["status"] == "failed" for r in rows),
              "missing": sum(r["status"] == "missing" for r in rows)}
    stats = mc_stats(rows, axes)
    summary = {"campaign": meta["name"], "fingerprint": meta.get("fingerprint"), "axes": axes,
               "kpis": list(kpi_mod.NAMES), "counts": counts, "runs": rows}
    if stats:
        summary["monte_carlo"] = stats
    columns = ["run"] + axes + ["status", "reason", "failed_at", "steps", "singular_fraction"] + list(kpi_mod.NAMES)
    _write_text(out / "summary.csv", series.rows_csv(columns, rows))
    _write_json(out / "summary.json", summary)
    if stats:
        group_axes = axes[:axes.index("sample")]
        mc_cols = group_axes + ["kpi", "runs", "failed", "n", "n_missing", "mean", "std", "p5", "p50", "p95"]
        _write_text(out / "summary_mc.csv", series.rows_csv(mc_cols, stats))
    return summary


# --- benchmark ---------------------------------------------------------------------------------------

class _MemorySampler:
    """Peak of the summed RSS of this process and all its descendants, sampled every 50 ms."""

    def __init__(self, interval=0.05):
        self.interval = interval
        self.peak = 0
        self._stop = threading.Event()

    def _sample(self):
        import psutil

        me = psutil.Process()
        total = 0
        for p in [me] + me.children(recursive=True):
            try:
                total += p.memory_info().rss
            except (psutil.NoSuchProcess, psutil.AccessDenied):
                pass
        self.peak = max(self.peak, total)

    def _loop(self):
        while not self._stop.wait(self.interval):
            self._sample()

    def __enter__(self):
        self._sample()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self.thread.join()


def _measure(campaign, jobs, make_report, keep_dir=None):
    import resource

    out = Path(keep_dir) if keep_dir else Path(tempfile.mkdtemp(prefix="armcosim-bench-"))
    try:
        with _MemorySampler() as mem:
            res = run_campaign(campaign, out, jobs=jobs, progress=False, make_report=make_report,
                               log=lambda *_: None)
        self_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        child_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        return dict(res, jobs=jobs or os.cpu_count(), peak_rss_tree_mb=mem.peak / 2 ** 20,
                    maxrss_self_mb=self_kb / 1024, maxrss_largest_child_mb=child_kb / 1024, out=str(out))
    finally:
        if not keep_dir:
            shutil.rmtree(out, ignore_errors=True)


def bench(name="thesis", jobs=None, speedup=False, make_report=True, sets=(), out_dir=None):
    """Time the whole campaign (fresh output folder); with speedup, also with jobs=1.

    Returns wall times [s] (total, runs, report), the summed RSS peak of the
    process tree [MiB] (psutil, sampled every 50 ms) and getrusage's
    max-RSS of this process and of its largest child, counts, steps, and
    with speedup the jobs=1 wall time and the ratio.
    """
    campaign = load(name, sets)
    steps = sum(t["steps"] for t in campaign.tasks)
    result = {"campaign": campaign.name, "runs": len(campaign.tasks), "steps": steps,
              "cpus": os.cpu_count(), "parallel": _measure(campaign, jobs, make_report, out_dir)}
    if speedup:
        result["serial"] = _measure(campaign, 1, make_report)
        result["speedup_runs"] = result["serial"]["runs_wall_s"] / result["parallel"]["runs_wall_s"]
        result["speedup"] = result["serial"]["wall_s"] / result["parallel"]["wall_s"]
    return result


def format_bench(result):
    """Human-readable lines of a bench() result."""
    lines = []
    for label in ("parallel", "serial"):
        r = result.get(label)
        if not r:
            continue
        lines.append("%s campaign, %d runs, %.2f M steps, --jobs %d on %d CPUs: %.1f s wall "
                     "(runs %.1f s, report %.1f s; %.0f run-seconds of CPU, %.1f us/step); "
                     "peak memory of the process tree %.0f MiB (largest single process %.0f MiB); "
                     "%d ok, %d failed"
                     % (result["campaign"], result["runs"], result["steps"] / 1e6, r["jobs"], result["cpus"],
                        r["wall_s"], r["runs_wall_s"], r["report_wall_s"], r["cpu_s"],
                        1e6 * r["cpu_s"] / max(result["steps"], 1), r["peak_rss_tree_mb"],
                        max(r["maxrss_self_mb"], r["maxrss_largest_child_mb"]), r["ok"], r["failed"]))
    if "speedup" in result:
        lines.append("speed-up over --jobs 1: %.2fx (runs only: %.2fx)" % (result["speedup"], result["speedup_runs"]))
    return "\n".join(lines)
