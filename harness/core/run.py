"""One closed-loop run: scenario -> master -> timeseries.csv, kpis.json, scenario.toml."""

import errno
import json
import os
import shutil
import time as _time
from pathlib import Path

import numpy as np

from . import budget, closed_loop, gains, kpis, native, pose_kpis, pose_signals, scenario as scn, schema, signals
from .closed_loop import REFERENCE, measured, torques
from .diagram import ConfigError
from .master import Master
from .model_info import ModelInfo


def base_columns(links=2):
    """The first columns of timeseries.csv, in order (a controller's other outputs follow).

    links "ur5": the UR5's (ur5_columns)."""
    if links == "ur5":
        return ur5_columns()
    return ("time",) + measured(links) + ("x", "y", "x_ref", "y_ref") + torques(links)


POSE = pose_kpis.POSE   # the UR5's tool pose outputs: x, y, z, qw..qz
JOINT_ORIGINS = tuple("joint%d_%s" % (i, c) for i in range(1, 7) for c in "xyz")   # for drawing the arm


def ur5_columns():
    """The first columns of a UR5 run's timeseries.csv: time, joints, tool pose, its reference,
    torques (the joint origins come after the controller's outputs and the disturbances)."""
    joints = schema.UR5_JOINTS
    return ("time",) + measured(joints) + POSE + tuple(c + "_ref" for c in POSE) + torques(joints)


MEASURED = measured()  # the 2-link arm's
MAX_LINKS = schema.MAX_JOINTS


class RunError(ValueError):
    """The scenario cannot be run (bad input); nothing was simulated."""


class NoSpaceError(RunError):
    """A file of the run could not be written: no space left on its device (errno ENOSPC)."""


def device_fmus(sc, base_dir):
    """{section: FMU path} of a resolved scenario's [sensor] and [actuator], those it has."""
    return {section: scn.find_fmu(sc[section]["fmu"], base_dir, sc["simulation"]["fmi"])
            for section in schema.DEVICES if section in sc}


def device_columns(links=2, sections=schema.DEVICES):
    """The columns a scenario's devices add to timeseries.csv, after the others: with a sensor, the
    controller's inputs as it measured them; with an actuator, the applied torques and `saturated`."""
    columns = ()
    if "sensor" in sections:
        columns += tuple(m + "_meas" for m in measured(links))
    if "actuator" in sections:
        columns += tuple("tau_act%d" % i for i in range(1, links + 1)) + ("saturated",)
    return columns


def fmu_defaults(path):
    """Start values of an FMU's parameters, by name, typed."""
    return {name: p.start for name, p in ModelInfo.of(path).parameters.items() if p.start is not None}


def resolve_scenario(raw, base_dir, unknown_parameters=True):
    """Resolve, check and fill a scenario: (scenario, {section: FMU path}) of the plant, the controller and
    the sensor and actuator where it has them.

    Every value is checked (harness.core.schema) before anything runs: ScenarioError
    or RunError, one line; a parameter the FMU does not have too, unless
    unknown_parameters is False. harness.studies.campaign checks each run's scenario so.
    Each FMU's table is then filled with its start values,
    and a run too big for this machine is refused (harness.core.budget).
    """
    sc = scn.resolve(raw, base_dir)
    fmus = {section: scn.find_fmu(sc[section]["fmu"], base_dir, sc["simulation"]["fmi"])
            for section in ("plant", "controller")}
    fmus.update(device_fmus(sc, base_dir))
    infos = {section: ModelInfo.of(path) for section, path in fmus.items()}
    declared = {section: info.parameters for section, info in infos.items()}
    given = '[plant] model = "ur5" (6 joints)' if scn.is_ur5(sc) else None
    problem = (schema.scenario_problem(sc, declared, unknown_parameters)
               or schema.links_problem(scn.joints(sc), infos, given))
    if problem:
        raise RunError(problem)
    try:
        native.choose(sc["simulation"]["loop"])   # "native" asked for and not built: refused here
    except native.NativeError as exc:
        raise RunError(str(exc)) from None
    problem = motor_limit(sc, declared)
    if problem:
        raise RunError(problem)
    # Fill every parameter from the FMUs' start values, so the file says all.
    for section, path in fmus.items():
        for key, value in fmu_defaults(path).items():
            sc[section].setdefault(key, value)
    try:
        gains.apply_time_scale(sc["controller"], declared["controller"])
    except gains.GainsError as exc:
        raise RunError(str(exc)) from None
    problem = budget.problem(sc, infos)
    if problem:
        raise RunError(problem)
    return sc, fmus


def motor_limit(sc, declared):
    """Give the controller its motor's torque limit (docs/scenarios.md, "[actuator]"); a message or None.

    With an actuator whose tau_max [N.m] is > 0 and a controller with a tau_max the scenario does
    not give (its FMU's start value is not given), the controller's becomes the actuator's; one
    given above the actuator's is refused; 0 (no limit of the controller's own) is allowed.
    """
    if "actuator" not in sc or "tau_max" not in declared["controller"]:
        return None
    actuator = sc["actuator"].get("tau_max", declared["actuator"]["tau_max"].start
                                  if "tau_max" in declared["actuator"] else 0.0)
    if not (schema.is_number(actuator) and actuator > 0.0):
        return None
    ctrl = sc["controller"]
    if "tau_max" not in ctrl:
        ctrl["tau_max"] = float(actuator)
    elif schema.is_number(ctrl["tau_max"]) and ctrl["tau_max"] > actuator:
        return ("[controller] tau_max = %s N.m is above [actuator] tau_max = %s N.m: the controller cannot "
                "command more than its motor gives (leave it out to take the motor's, or 0 for no limit "
                "of its own)" % (schema.as_toml(ctrl["tau_max"]), schema.as_toml(actuator)))
    return None


class Prepared:
    """A resolved scenario with its signals, ready to simulate."""

    def __init__(self, source, sets=(), reference_csv=None):
        raw, base_dir = scn.load(source) if not isinstance(source, dict) else (source, Path.cwd())
        raw = scn.apply_sets(raw, scn.anchor_paths(sets, Path.cwd()))
        if reference_csv is not None:
            raw["reference"] = {"type": "csv", "path": str(Path(reference_csv).resolve())}
        self.base_dir = base_dir
        sc, fmus = resolve_scenario(raw, base_dir)
        self.plant_fmu, self.ctrl_fmu = fmus["plant"], fmus["controller"]
        self.device_fmus = {s: fmus[s] for s in schema.DEVICES if s in fmus}  # those the scenario has
        sim = sc["simulation"]
        self.n = scn.n_steps(sim)
        self.t = sim["start"] + sim["step"] * np.arange(self.n + 1)
        self.ur5 = scn.is_ur5(sc)
        self.links = scn.joints(sc)
        try:
            if self.ur5:
                self.ref = pose_signals.reference(sc["reference"], self.t)
            else:
                self.ref = signals.reference(sc["reference"], self.t, base_dir)
                signals.check_reachable(self.ref, [sc["plant"]["l%d" % i] for i in range(1, self.links + 1)], self.t)
            self.tau_d = signals.disturbance(sc["disturbance"], self.t, sc["noise"]["seed"], self.links)
            self.noise = signals.sensor_noise(sc["noise"], self.t, sc["noise"]["seed"])
        except signals.SignalError as exc:
            raise RunError(str(exc)) from None
        self.scenario = sc

    def diagram(self, sources="arrays"):
        """The scenario's closed loop as a harness.core.diagram.Diagram (harness.core.closed_loop)."""
        return closed_loop.diagram(self, sources)

    def master(self):
        """A Master of the scenario's closed loop with its signals as arrays, as `harness run` steps it."""
        sim = self.scenario["simulation"]
        return Master(self.diagram(), sim["ordering"], sim["loop"])


def simulate(prepared, on_progress=None, decimation=None):
    """Run the master; returns (Result, table) where table maps CSV column -> array.

    decimation: the rows that will be stored (default the scenario's); the
    master reads Boolean outputs only there (and wherever an FMU logged).
    """
    sim = prepared.scenario["simulation"]
    with prepared.master() as master:
        try:
            result = master.run(decimation or sim["decimation"], on_progress)
        except (ConfigError, KeyError) as exc:
            raise RunError(str(exc).strip('"')) from None
    cols = {name: i for i, name in enumerate(result.columns)}
    rec = result.record
    rows = len(result.time)
    links = prepared.links
    ur5 = prepared.ur5
    plant_side = measured(links) + (POSE + JOINT_ORIGINS if ur5 else ("x", "y"))
    references = tuple(prepared.ref.columns()) if ur5 else REFERENCE
    table = {"time": result.time}
    for name in base_columns("ur5" if ur5 else links)[1:]:  # the plant's outputs, then the reference and torque at the controller
        source = "plant." if name in plant_side else "controller."
        table[name] = rec[:, cols[source + name]]
    for name, column in result.signals().items():  # the controller's other outputs
        comp, _, var = name.partition(".")
        if comp == "controller" and var not in torques(links) and var not in references and var not in plant_side:
            table[var] = column
    for j, name in enumerate(result.bool_columns):
        if name.partition(".")[0] not in schema.DEVICES:
            table[name.partition(".")[2]] = result.bool_record[:, j]
    for i in range(1, links + 1):
        table["tau_d%d" % i] = rec[:, cols["plant.tau_d%d" % i]]
    if ur5:
        table.update({name: rec[:, cols["plant." + name]] for name in JOINT_ORIGINS})
    if prepared.device_fmus:
        table.update(_device_table(result, prepared, cols))
    assert all(len(v) == rows for v in table.values())
    return result, table


def _device_table(result, prepared, cols):
    """The device columns (device_columns) of a run: the sensor's outputs, the actuator's torques
    and its `saturated` (-1 where not read, as every Boolean)."""
    table = {}
    for name in device_columns(prepared.links, tuple(prepared.device_fmus)):
        if name == "saturated":
            table[name] = result.bool_record[:, result.bool_columns.index("actuator.saturated")]
        elif name.startswith("tau_act"):
            table[name] = result.record[:, cols["actuator.tau" + name[len("tau_act"):]]]
        else:
            table[name] = result.record[:, cols["sensor." + name]]
    return table


def _fail_on_guard(result, table):
    """A controller that had to guard a singularity did not run its law: the run failed.

    The time series stays complete (what the guarded law did is worth seeing);
    the reason quotes the controller's own warning.
    """
    flag = table.get("singular")
    if flag is None or not (flag == 1).any():
        return
    first = int(np.argmax(flag == 1))
    warnings = [text for status, text in (result.messages or {}).get("controller", []) if status == 1
                and "singular" in text]
    result.status = "failed"
    result.failed_at = float(table["time"][first])
    result.reason = ("the controller guarded a singular configuration or an unreachable reference "
                     "from t = %.6g s (singular = true; [simulation] on_singular = \"warn\" keeps such "
                     "runs ok): %s" % (result.failed_at, warnings[0] if warnings else "no warning logged"))


def compute_kpis(table, reference_type=None):
    """The KPIs of a full-rate table (harness.core.kpis); reference_type ([reference] type) sets the problem.

    A "point" reference is regulation, any other tracking (kpis.problem_of); None leaves
    rms_error_after_transient None. With an actuator (tau_act* and `saturated` columns) the torque
    KPIs are of the applied torques tau_act*, and chattering_command of the commands tau*.
    """
    if "z" in table and "qw_ref" in table:   # a UR5 run (harness.core.pose_kpis)
        if len(table["time"]) < 2:
            return {name: None for name in pose_kpis.NAMES}
        return pose_kpis.compute(table, kpis.problem_of(reference_type))
    commands = [table[name] for name in torques(MAX_LINKS) if name in table]
    applied = [table["tau_act%d" % i] for i in range(1, len(commands) + 1) if "tau_act%d" % i in table]
    if len(table["time"]) < 2:
        return {name: None for name in kpis.NAMES + (kpis.COMMAND if applied else ())}
    # with an actuator the torque KPIs are of the torque the arm felt, the command's variation beside them
    return kpis.compute(table["time"], table["x"], table["y"], table["x_ref"], table["y_ref"], *(applied or commands),
                        problem=kpis.problem_of(reference_type), saturated=table.get("saturated"),
                        commands=commands if applied else None)


def _atomic_write(path, text):
    tmp = path.with_name("." + path.name + ".tmp")
    try:
        tmp.write_text(text)
    except OSError:
        tmp.unlink(missing_ok=True)  # a file cut short by a full disk does not stay to fill it
        raise
    os.replace(tmp, path)


def write_csv(path, table, decimation=1):
    """Rows 0, d, 2d, ... and always the last; floats in shortest round-trip form."""
    rows = len(table["time"])
    idx = np.arange(0, rows, decimation)
    if rows and idx[-1] != rows - 1:
        idx = np.append(idx, rows - 1)
    names = list(table)
    cols = []
    for name in names:
        col = table[name][idx]
        cols.append(col.astype(int).tolist() if col.dtype.kind in "iub" else col.tolist())
    lines = [",".join(names)]
    lines += [",".join(map(repr, row)) for row in zip(*cols)]
    _atomic_write(path, "\n".join(lines) + "\n")


def execute(prepared, out_dir, on_progress=None, store_decimation=None, on_table=None):
    """Simulate and write the run's three files into out_dir; returns the kpis.json dict.

    on_table(table), if given, receives the full-rate table (CSV column -> array)
    before the decimated CSV is written. A time series that would not fit out_dir's
    free space is refused before the run (RunError); a write that finds no space
    left ends the run with NoSpaceError.
    """
    infos = {"plant": ModelInfo.of(prepared.plant_fmu), "controller": ModelInfo.of(prepared.ctrl_fmu)}
    infos.update({section: ModelInfo.of(path) for section, path in prepared.device_fmus.items()})
    problem = budget.disk_problem(prepared.scenario, infos, out_dir, store_decimation)
    if problem:
        raise RunError(problem)
    try:
        return _execute(prepared, Path(out_dir), on_progress, store_decimation, on_table)
    except OSError as exc:
        if exc.errno == errno.ENOSPC:
            raise NoSpaceError("no space left on device") from None
        raise


def recorded(sc, fmus):
    """The scenario a run folder records (its scenario.toml) of a resolved scenario and its {section: FMU
    path} (resolve_scenario's): a CSV reference as the folder's own copy reference.csv, FMUs by name or path."""
    resolved = dict(sc)
    if sc["reference"]["type"] == "csv":
        resolved = dict(sc, reference={"type": "csv", "path": "reference.csv"})
    for section, path in fmus.items():
        # An FMU given by bare name, or one of the project's, by name (a run folder moves between
        # machines); one given by a path elsewhere by its absolute path, which runs again from
        # wherever the written scenario is read.
        given = Path(sc[section]["fmu"])
        bare = len(given.parts) == 1 or path.parent == scn.project_fmus(sc["simulation"]["fmi"]).resolve()
        resolved[section] = dict(sc[section], fmu=path.name if bare else str(path))
    return resolved


def _execute(prepared, out_dir, on_progress, store_decimation, on_table):
    out_dir.mkdir(parents=True, exist_ok=True)
    sc = prepared.scenario
    if sc["reference"]["type"] == "csv":  # the run folder carries its own copy of the table
        src = Path(sc["reference"]["path"])
        src = src if src.is_absolute() else prepared.base_dir / src
        if src.resolve() != (out_dir / "reference.csv").resolve():
            shutil.copyfile(src, out_dir / "reference.csv")
    fmus = dict({"plant": prepared.plant_fmu, "controller": prepared.ctrl_fmu}, **prepared.device_fmus)
    _atomic_write(out_dir / "scenario.toml", scn.dump(recorded(sc, fmus)))
    wall = _time.perf_counter()
    dec = store_decimation or sc["simulation"]["decimation"]
    result, table = simulate(prepared, on_progress, dec)
    wall = _time.perf_counter() - wall
    if on_table is not None:
        on_table(table)
    write_csv(out_dir / "timeseries.csv", table, dec)
    if result.status == "ok" and sc["simulation"]["on_singular"] == "fail":
        _fail_on_guard(result, table)
    report = {"status": result.status}
    if result.status != "ok":
        report["reason"] = result.reason
        report["failed_at"] = result.failed_at
    report["name"] = sc.get("name", "")
    report["steps"] = max(len(table["time"]) - 1, 0)
    report["kpis"] = compute_kpis(table, sc["reference"].get("type", schema.default_type("reference")))
    report["singular_fraction"] = (float(np.mean(table["singular"][table["singular"] >= 0]))
                                   if "singular" in table and (table["singular"] >= 0).any() else None)
    _atomic_write(out_dir / "kpis.json", json.dumps(report, indent=2, allow_nan=False) + "\n")
    # not in kpis.json: the files of two identical runs must be identical, whichever loop ran
    return dict(report, wall_time_s=wall, loop=result.loop)
