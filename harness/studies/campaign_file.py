"""The campaign file format: a campaign TOML read, checked and normalized into a spec.

`normalize` turns a definition (the TOML table) into the JSON-able spec that
harness.studies.campaign expands into runs; every key and its meaning are in
docs/campaigns.md. Built-in campaigns are the TOML files of harness/campaigns/,
built-in gains files those of harness/campaigns/gains/.
"""

import math
import re
import tomllib
from pathlib import Path

from ..core import scenario as scn
from ..core import arms_study, thesis, ur5_study

BUILTIN_DIR = Path(__file__).resolve().parents[1] / "campaigns"
GAINS_DIR = BUILTIN_DIR / "gains"
_NAME = re.compile(r"^[A-Za-z0-9_.+-]+$")
TOP_KEYS = {"name", "description", "base", "problem", "problems", "variants", "variant", "gains", "gains_best",
            "controllers", "controller", "set", "store_decimation", "sweep", "monte_carlo", "matrix"}
# The built-in matrices a campaign without a file base expands (`matrix`, default "thesis"):
# the planar arm's, the UR5's and the built-in arms' (docs/campaigns.md, "The keys of a campaign file").
MATRICES = {"thesis": thesis, "spatial": ur5_study, "arms": arms_study}


def matrix_of(spec):
    """The module of a spec's built-in matrix (harness.core.thesis or harness.core.ur5_study)."""
    return MATRICES[spec.get("matrix", "thesis")]


class CampaignError(ValueError):
    """The campaign definition or its output folder is unusable (one-line message)."""


def builtin_names():
    """The built-in campaigns: the names of harness/campaigns/*.toml."""
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


def builtin_gains():
    """The built-in gains files: the names of harness/campaigns/gains/*.toml."""
    return sorted(p.stem for p in GAINS_DIR.glob("*.toml"))


def gains_path(source):
    """The path of a gains file given on the command line: a file, else a built-in gains file's name.

    A name that is neither stays the path it names (relative to the current folder), which
    the campaign then fails to read with the file's own message.
    """
    path = Path(source)
    builtin = GAINS_DIR / (str(source) + ".toml")
    if not path.is_file() and "/" not in str(source) and builtin.is_file():
        return str(builtin)
    return str(path.resolve())


def check_sets(sets, where):
    """A copy of the list of 'section.key=value' strings sets, checked (CampaignError naming where)."""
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
    """(raw TOML dict, base_dir, origin, name) of a built-in name or a campaign file."""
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
    matrix = raw.get("matrix", "thesis")
    if matrix not in MATRICES:
        raise CampaignError("matrix = %r is not one of %s" % (matrix, ", ".join(MATRICES)))
    if matrix != "thesis":   # a thesis campaign's spec (and fingerprint) stays what it was
        if "base" in raw:
            raise CampaignError("matrix = %r names a built-in matrix; a file base has none" % matrix)
        spec["matrix"] = matrix
    m = MATRICES[matrix]
    spec["base"], spec["problems"] = _base_and_problems(raw, base_dir, m)
    thesis_base = spec["base"] is None
    custom_v = raw.get("variant", {})
    custom_c = raw.get("controller", {})
    for what, table in (("variant", custom_v), ("controller", custom_c)):
        if not isinstance(table, dict) or not all(isinstance(v, dict) for v in table.values()):
            raise CampaignError("[%s.NAME] tables define custom %ss" % (what, what))
    spec["variants"] = _axis_entries("variant", raw.get("variants"), custom_v, thesis_base,
                                     m.VARIANTS, "ideal", ["base"])
    base_type = None if thesis_base else (spec["base"]["scenario"].get("controller") or {}).get("type", "controller")
    spec["controllers"] = _axis_entries("controller", raw.get("controllers"), custom_c, thesis_base,
                                        m.CONTROLLERS, None, [str(base_type)])
    spec["set"] = check_sets(raw.get("set", []), "set")
    dec = raw.get("store_decimation", 1)
    if isinstance(dec, bool) or not isinstance(dec, int) or dec < 1:
        raise CampaignError("store_decimation = %r must be a positive integer" % (dec,))
    spec["store_decimation"] = dec
    gains_file = raw.get("gains")
    if gains_file is not None and (not isinstance(gains_file, str) or not gains_file):
        raise CampaignError("gains = %r must be the name of a gains file (a `tune` output)" % (gains_file,))
    spec["gains"] = None if gains_file is None else str((Path(base_dir) / gains_file).resolve())
    best = raw.get("gains_best", False)
    if not isinstance(best, bool) or (best and gains_file is None):
        raise CampaignError("gains_best = %r must be true or false, and true only with a gains file" % (best,))
    spec["gains_best"] = best
    spec["sweeps"] = _sweeps(raw.get("sweep", []))
    spec["monte_carlo"] = _monte_carlo(raw.get("monte_carlo"))
    names = ["problem", "variant", "controller"] + [s["name"] for s in spec["sweeps"]]
    if spec["monte_carlo"]:
        names += ["sample"] + [d["name"] for d in spec["monte_carlo"]["draws"]]
    if len(set(names)) != len(names):
        raise CampaignError("axis names must be unique: %s" % ", ".join(names))
    return spec


def _base_and_problems(raw, base_dir, matrix=thesis):
    """(spec's base, problems): None and the matrix's problems, or the scenario file and its label."""
    base = raw.get("base")
    if base is None:
        if "problem" in raw:
            raise CampaignError("'problem' labels a file base; for the thesis matrix use problems = [...]")
        problems = raw.get("problems", list(matrix.PROBLEMS))
        if not isinstance(problems, list) or not problems:
            raise CampaignError("problems must be a non-empty list")
        for p in problems:
            if p not in matrix.PROBLEMS:
                raise CampaignError("problem %r is not one of %s" % (p, ", ".join(matrix.PROBLEMS)))
        return None, list(problems)
    if not isinstance(base, str):
        raise CampaignError("base must be a scenario file name")
    if "problems" in raw:
        raise CampaignError("with a file base, name its problem with problem = \"...\", not problems")
    path = (Path(base_dir) / base).resolve()
    try:
        sc, sc_dir = scn.load(path)
    except scn.ScenarioError as exc:
        raise CampaignError("base: %s" % exc) from None
    return {"file": str(path), "dir": str(sc_dir), "scenario": sc}, [_name(raw.get("problem", path.stem), "problem")]


def _sweeps(sweeps):
    """The [[sweep]] tables checked: [{"name", "key", "values"}]."""
    if not isinstance(sweeps, list):
        raise CampaignError("[[sweep]] entries must be tables")
    out = []
    for i, sw in enumerate(sweeps):
        where = "sweep %d" % (i + 1)
        if not isinstance(sw, dict) or set(sw) - {"key", "values", "name"}:
            raise CampaignError("%s: keys are key, values, name" % where)
        key = _check_key(sw.get("key"), where)
        values = sw.get("values")
        if not isinstance(values, list) or not values:
            raise CampaignError("%s: values must be a non-empty list" % where)
        out.append({"name": _name(sw.get("name", key), where), "key": key, "values": values})
    return out


def _monte_carlo(mc):
    """The [monte_carlo] table checked: {"samples", "seed", "draws"}, or None without one."""
    if mc is None:
        return None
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
    return {"samples": n, "seed": seed, "draws": draws}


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
        sets = check_sets(entry.get("set", []), "[%s.%s]" % (what, name))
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
