"""Campaigns: a campaign's spec expanded into its runs, each a scenario with the files it needs.

A campaign is the product of axes over a base scenario (problem x variant x
controller [x sweep values] [x Monte Carlo sample]). `load` reads a built-in
name or a campaign file (harness.studies.campaign_file checks it), and
`Campaign` applies each run's overrides in order (its controller's set, the
gains file's gains, its variant's set, the campaign's set, --set, the sweep
values, the Monte Carlo draws), checks every value before any run starts and
fingerprints the whole. The file format, the built-in campaigns and gains
files and the order of overrides: docs/campaigns.md. The runs run in
harness.studies.campaign_run.
"""

import copy
import hashlib
import itertools
import json
import re
import zlib
from pathlib import Path

import numpy as np

from ..core import kpis as kpi_mod
from ..core import scenario as scn
from ..cosim import model_info
from .campaign_file import CampaignError, check_sets, gains_path, matrix_of, normalize, read_definition

FORMAT = 1


def _safe(text):
    out = re.sub(r"[^A-Za-z0-9_.+=-]", "_", str(text))
    return out or "_"


def _fmt_axis(value):
    if isinstance(value, float):
        return repr(value)
    return str(value)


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


def _check_values(raw, base_dir, where):
    """Refuse a run whose scenario holds a malformed value, with `harness run`'s own checker.

    So a bad value in a set, a sweep or a draw stops the campaign before any run starts.
    A parameter the run's FMU does not have fails only that run: a sweep may cover
    controllers that lack its key. Returns harness.core.run.Resolved: the resolved scenario, {section:
    FMU path} of the plant, the controller and the sensor and actuator where the run has them, ...
    """
    from ..core.run import RunError, resolve_scenario

    try:
        return resolve_scenario(raw, base_dir, unknown_parameters=False)
    except (scn.ScenarioError, RunError) as exc:
        raise CampaignError("%s: %s" % (where, exc)) from None


def _apply_sets(raw, sets, where):
    """scn.apply_sets, its error a CampaignError naming the run (where)."""
    try:
        return scn.apply_sets(raw, sets)
    except scn.ScenarioError as exc:
        raise CampaignError("%s: %s" % (where, exc)) from None


def _steps(raw):
    """The number of co-simulation steps of a scenario (0 if its times are not numbers)."""
    sim = dict(scn.SIMULATION, **(raw.get("simulation") or {}))
    try:
        return scn.n_steps({k: float(sim[k]) for k in ("start", "stop", "step")})
    except (TypeError, ValueError, ZeroDivisionError):
        return 0


class Campaign:
    """A normalized campaign: its spec, its runs (tasks) and the files they need."""

    def __init__(self, spec, origin="", cli_sets=()):
        self.spec = spec
        self.origin = origin
        self.cli_sets = scn.anchor_paths(check_sets(list(cli_sets), "--set"), Path.cwd())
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
                if status != "ok" and not self.spec.get("gains_best"):
                    raise CampaignError("gains file %s: [%s.%s] was not tuned (status = %r)"
                                        % (path, problem, controller, status))
                # gains_best: a table not tuned sets the best gains its search found (time_scale
                # written), or none (no evaluation ran ok: the scenario's gains)
                found = status == "ok" or "time_scale" in entry
                out[(problem, controller)] = gains_mod.gains_of(entry) if found else {}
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
        raw, base_dir, plain, source = self._base_scenario(problem, variant, ctrl)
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
        # Every value checked before any run starts; this also finds the run's FMUs.
        sc, fmus = _check_values(_apply_sets(raw, sets, where), base_dir, where)[:2]
        self._check_gain_names(problem, ctrl, fmus["controller"])
        if sample is not None:
            axes["sample"] = sample
            draws = self._draw_sets(_apply_sets(raw, sets, where), fmus, variates, sample, defaults_cache, axes,
                                    where)
            extra.append("sample=%04d" % sample)
            where = "run %s/%s" % (rid, ",".join(extra))
            sets += draws
            sc, fmus = _check_values(_apply_sets(raw, sets, where), base_dir, where)[:2]   # the drawn values too
        if extra:
            rid += "/" + ",".join(extra)
        if not plain:
            sc["name"] = "%s/%s" % (spec["name"], rid)
        # The run's scenario is the resolved one, as `harness run` resolves the source and the sets:
        # resolving it again in the worker gives it back (only its FMU files are the campaign's copies).
        files = self._attach_files(sc, fmus, base_dir, where)
        return {"id": rid, "axes": axes, "scenario": sc, "files": files, "steps": _steps(sc),
                "store_decimation": spec["store_decimation"], "source": source, "sets": sets}

    def _base_scenario(self, problem, variant, ctrl):
        """(scenario, its folder, plain, source) a run starts from: plain if it is a thesis cell as it is;
        source what `harness run` takes for it, a built-in name or the base file."""
        spec = self.spec
        if spec["base"] is None:
            plain = (variant["from"] == variant["name"] and ctrl["from"] == ctrl["name"]
                     and not variant["set"] and not ctrl["set"] and not spec["sweeps"] and not spec["monte_carlo"])
            matrix = matrix_of(spec)
            kind = next(name for name, module in scn.MATRICES.items() if module is matrix)
            return (matrix.scenario(problem, variant["from"], ctrl["from"]), Path.cwd(), plain,
                    "%s/%s/%s/%s" % (kind, problem, variant["from"], ctrl["from"]))
        return copy.deepcopy(spec["base"]["scenario"]), Path(spec["base"]["dir"]), False, spec["base"]["file"]

    def _draw_sets(self, raw, fmus, variates, sample, defaults_cache, axes, where):
        """--set assignments of sample's Monte Carlo draws (each from its nominal in raw); adds them to axes."""
        draw_sets = []
        for d in self.spec["monte_carlo"]["draws"]:
            section, key = d["key"].split(".", 1)
            nominal = (raw.get(section) or {}).get(key)
            if nominal is None and section in fmus:
                path = fmus[section]
                if path not in defaults_cache:
                    from ..core.run import fmu_defaults
                    defaults_cache[path] = fmu_defaults(model_info.ModelInfo.of(path))
                nominal = defaults_cache[path].get(key)
            if d["dist"] != "seed" and "low" not in d and not ("mean" in d and "std" in d):
                if isinstance(nominal, bool) or not isinstance(nominal, (int, float)):
                    raise CampaignError("%s: draw %s needs a numeric nominal value, the scenario has %r"
                                        % (where, d["key"], nominal))
            value = _draw_value(d, variates[d["key"]][sample], nominal)
            axes[d["name"]] = value
            draw_sets.append(scn.setting(d["key"], value))
        return draw_sets

    def _attach_files(self, raw, fmus, base_dir, where):
        """{name: sha256} of the run's FMUs and reference table, the scenario pointed at those names."""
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
        return files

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

    gains: a gains file (relative to the current folder, or a built-in gains file's name)
    replacing the campaign's own.
    """
    raw, base_dir, origin, stem = read_definition(source)
    spec = normalize(raw, base_dir, stem)
    if gains is not None:
        spec["gains"] = gains_path(gains)
    return Campaign(spec, origin, sets)
