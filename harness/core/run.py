"""One closed-loop run in three steps: `prepare` (the scenario resolved and checked, its FMUs found
once, its arm described, its signals and diagram made), `simulate` (the master: the full-rate table),
`write` (timeseries.csv, kpis.json, scenario.toml); `execute` does the last two and returns a RunResult."""

import dataclasses
import errno
import json
import os
import shutil
import time as _time
import typing
from pathlib import Path

import numpy as np

from . import arms, budget, closed_loop, gains, kpis, scenario as scn, schema, signals, start_pose
from ..cosim import native
from ..cosim.diagram import ConfigError
from ..cosim.master import Master
from ..cosim.model_info import ModelInfo
from ..fmus import locations


class RunError(ValueError):
    """The scenario cannot be run (bad input); nothing was simulated."""


class NoSpaceError(RunError):
    """A file of the run could not be written: no space left on its device (errno ENOSPC)."""


@dataclasses.dataclass
class RunResult:
    """One run: status "ok" or "failed", its reason, KPIs and full-rate time series.

    series maps each timeseries.csv column (time [s], theta1 [rad], x [m], tau1 [N.m], ...) to a
    numpy array over every communication point; report is kpis.json as written; loop the stepping
    loop that ran ("native", "python"); arm the run's harness.core.arms.Arm.
    """

    status: str
    reason: str
    failed_at: float | None
    kpis: dict
    series: dict
    scenario: dict
    out: Path | None = None
    steps: int = 0
    wall_time_s: float = dataclasses.field(default=0.0, repr=False)
    loop: str = None
    arm: arms.Arm = dataclasses.field(default=None, repr=False)
    report: dict = dataclasses.field(default=None, repr=False)

    @property
    def ok(self):
        return self.status == "ok"


class Resolved(typing.NamedTuple):
    """A scenario resolved and checked (resolve_scenario): the scenario, {section: FMU path} and
    {section: ModelInfo} of its plant, controller and devices, and the stepping loop that will run."""

    scenario: dict
    fmus: dict
    infos: dict
    loop: str


def fmu_defaults(info):
    """Start values of an FMU's parameters (its ModelInfo), by name, typed."""
    return {name: p.start for name, p in info.parameters.items() if p.start is not None}


def resolve_scenario(raw, base_dir, unknown_parameters=True):
    """Resolve, check and fill a scenario: a Resolved (the scenario, its FMUs and their ModelInfo, the
    plant's, the controller's and the sensor's and actuator's where it has them, and its stepping loop).

    Every value is checked (harness.core.schema) before anything runs: ScenarioError
    or RunError, one line; a parameter the FMU does not have too, unless
    unknown_parameters is False. harness.studies.campaign checks each run's scenario so.
    Each FMU's table is then filled with its start values,
    and a run too big for this machine is refused (harness.core.budget).
    """
    sc = scn.resolve(raw, base_dir)
    arm = arms.describe(sc)
    fmus = {section: scn.find_fmu(sc[section]["fmu"], base_dir, sc["simulation"]["fmi"])
            for section in ("plant", "controller") + schema.DEVICES if section in sc}
    infos = {section: ModelInfo.of(path) for section, path in fmus.items()}
    declared = {section: info.parameters for section, info in infos.items()}
    problem = (schema.scenario_problem(sc, declared, unknown_parameters)
               or schema.links_problem(arm.joints, infos, arm.given()))
    if problem:
        raise RunError(problem)
    try:   # chosen once: "native" asked for and not built is refused here
        loop = native.choose(sc["simulation"]["loop"], locations.native_dir())
    except native.NativeError as exc:
        raise RunError(str(exc)) from None
    problem = motor_limit(sc, declared)
    if problem:
        raise RunError(problem)
    # Fill every parameter from the FMUs' start values, so the file says all.
    for section, info in infos.items():
        for key, value in fmu_defaults(info).items():
            sc[section].setdefault(key, value)
    try:
        gains.apply_time_scale(sc["controller"], declared["controller"])
    except gains.GainsError as exc:
        raise RunError(str(exc)) from None
    problem = budget.problem(sc, infos)
    if problem:
        raise RunError(problem)
    return Resolved(sc, fmus, infos, loop)


def motor_limit(sc, declared):
    """Give the controller its motor's torque limit (docs/scenarios.md, "[actuator]"); a message or None.

    With an actuator whose limit [N.m] is > 0 and a controller with a limit the scenario does not
    give (its FMU's start value is not given), the controller's becomes the actuator's; one given
    above the actuator's is refused; 0 (no limit of the controller's own) is allowed. The limits
    pair by name: `tau_max`, or per joint tau_max1..N (a spatial arm's; an actuator's tau_max<i> of
    0 is its common tau_max).
    """
    if "actuator" not in sc:
        return None
    controller, actuator = declared["controller"], declared["actuator"]
    names = ["tau_max"] if "tau_max" in controller else [n for n in controller if n.startswith("tau_max")
                                                         and n[len("tau_max"):].isdigit()]

    def actuator_value(name):
        if name in actuator:
            return sc["actuator"].get(name, actuator[name].start)
        return None

    common = actuator_value("tau_max") or 0.0
    ctrl = sc["controller"]
    for name in names:
        limit = actuator_value(name) if name != "tau_max" else common
        if not (schema.is_number(limit) and limit > 0.0):
            limit = common
        if not (schema.is_number(limit) and limit > 0.0):
            continue
        if name not in ctrl:
            ctrl[name] = float(limit)
        elif schema.is_number(ctrl[name]) and ctrl[name] > limit:
            return ("[controller] %s = %s N.m is above [actuator] %s = %s N.m: the controller cannot "
                    "command more than its motor gives (leave it out to take the motor's, or 0 for no limit "
                    "of its own)" % (name, schema.as_toml(ctrl[name]), name if name in actuator else "tau_max",
                                     schema.as_toml(limit)))
    return None


class Prepared:
    """A resolved scenario with its FMUs, arm, signals and loop, ready to simulate (`prepare`)."""

    def __init__(self, source, sets=(), reference_csv=None):
        raw, base_dir = scn.load(source) if not isinstance(source, dict) else (source, Path.cwd())
        raw = scn.apply_sets(raw, scn.anchor_paths(sets, Path.cwd()))
        if reference_csv is not None:
            raw["reference"] = {"type": "csv", "path": str(Path(reference_csv).resolve())}
        self.base_dir = base_dir
        sc, self.fmus, self.infos, self.loop = resolve_scenario(raw, base_dir)
        self.arm = arms.describe(sc)
        self.plant_fmu, self.ctrl_fmu = self.fmus["plant"], self.fmus["controller"]
        self.device_fmus = {s: self.fmus[s] for s in schema.DEVICES if s in self.fmus}  # those the scenario has
        sim = sc["simulation"]
        # each rated component's multiple of the base step (checked by scenario.resolve)
        self.factors = {section: scn.factor(sc, section) for section in schema.RATED if section in sc}
        self.n = scn.n_steps(sim)
        self.t = sim["start"] + sim["step"] * np.arange(self.n + 1)
        self.links = self.arm.joints
        try:
            # a problem relative to the start, as the targets it gives at this start
            self.reference_table = self.arm.absolute_reference(
                sc["reference"], lambda: start_pose.of(self.plant_fmu, self.arm.home_plant(sc["plant"])))
            self.ref = self.arm.reference(self.reference_table, self.t, base_dir)
            self.arm.check_reachable(self.ref, sc["plant"], self.t)
            self.tau_d = signals.disturbance(sc["disturbance"], self.t, sc["noise"]["seed"], self.links)
            self.noise = signals.sensor_noise(sc["noise"], self.t, sc["noise"]["seed"])
        except signals.SignalError as exc:
            raise RunError(str(exc)) from None
        self.scenario = sc
        self._diagram = None

    def diagram(self, sources="arrays"):
        """The scenario's closed loop as a harness.cosim.diagram.Diagram (harness.core.closed_loop); the
        arrays form is made once."""
        if sources != "arrays":
            return closed_loop.diagram(self, sources)
        if self._diagram is None:
            self._diagram = closed_loop.diagram(self, sources)
        return self._diagram

    def master(self):
        """A Master of the scenario's closed loop with its signals as arrays, as `harness run` steps it."""
        return Master(self.diagram(), self.scenario["simulation"]["ordering"], self.loop, locations.native_dir())


def prepare(source, sets=(), reference_csv=None):
    """Step one: a Prepared run of a scenario (a built-in name, a TOML file or a dict) with --set
    assignments; ScenarioError or RunError in one line."""
    return Prepared(source, sets, reference_csv)


def simulate(prepared, on_progress=None, decimation=None):
    """Step two: run the master; returns (Result, table) where table maps CSV column -> array.

    decimation: the rows that will be stored (default the scenario's); the
    master reads Boolean outputs only there (and wherever an FMU logged).
    """
    sim = prepared.scenario["simulation"]
    with prepared.master() as master:
        try:
            result = master.run(decimation or sim["decimation"], on_progress)
        except ConfigError as exc:
            raise RunError(str(exc).strip('"')) from None
    return result, assemble(result, prepared)


def assemble(result, prepared):
    """The run's table {CSV column: array} from the master's record, in the arm's column order
    (harness.core.arms.Arm.columns) with the controller's other outputs and Booleans after its base ones."""
    arm = prepared.arm
    cols = {name: i for i, name in enumerate(result.columns)}
    rec = result.record
    plant_side = arm.plant_columns()
    table = {"time": result.time}
    for name in arm.base_columns()[1:]:  # the plant's outputs, then the reference and torque at the controller
        source = "plant." if name in plant_side else "controller."
        table[name] = rec[:, cols[source + name]]
    skip = set(arms.torques(arm.joints)) | set(arm.reference_columns) | set(plant_side)
    for name, column in result.signals().items():  # the controller's other outputs
        comp, _, var = name.partition(".")
        if comp == "controller" and var not in skip:
            table[var] = column
    for j, name in enumerate(result.bool_columns):
        if name.partition(".")[0] not in schema.DEVICES:
            table[name.partition(".")[2]] = result.bool_record[:, j]
    for i in range(1, arm.joints + 1):
        table["tau_d%d" % i] = rec[:, cols["plant.tau_d%d" % i]]
    table.update({name: rec[:, cols["plant." + name]] for name in arm.trailing_plant_columns()})
    table.update(_device_table(result, prepared, cols))
    table.update(arm.limit_table(table))
    assert all(len(v) == len(result.time) for v in table.values())
    return table


def _device_table(result, prepared, cols):
    """The device columns (harness.core.arms.device_columns) of a run: the sensor's outputs, the actuator's
    torques and its `saturated` (-1 where not read, as every Boolean)."""
    table = {}
    for name in arms.device_columns(prepared.links, tuple(prepared.device_fmus)):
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


def compute_kpis(table, arm, reference_type=None):
    """The KPIs of a full-rate table of an arm's run (harness.core.arms.Arm.compute_kpis); reference_type
    ([reference] type) sets the problem (kpis.problem_of): a "point" reference is regulation, any other
    tracking; None leaves rms_error_after_transient None. With an actuator (tau_act* and `saturated`
    columns) the torque KPIs are of the applied torques tau_act*, and chattering_command of the commands tau*.
    """
    return arm.compute_kpis(table, kpis.problem_of(reference_type))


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


def execute(prepared, out_dir, on_progress=None, store_decimation=None):
    """Simulate and write the run's three files into out_dir; returns the RunResult.

    A time series that would not fit out_dir's free space is refused before the run (RunError); a
    write that finds no space left ends the run with NoSpaceError.
    """
    problem = budget.disk_problem(prepared.scenario, prepared.infos, out_dir, store_decimation)
    if problem:
        raise RunError(problem)
    out_dir = Path(out_dir)
    try:
        begin(prepared, out_dir)
        wall = _time.perf_counter()
        dec = store_decimation or prepared.scenario["simulation"]["decimation"]
        result, table = simulate(prepared, on_progress, dec)
        wall = _time.perf_counter() - wall
        report = write(prepared, result, table, out_dir, dec, begun=True)
    except OSError as exc:
        if exc.errno == errno.ENOSPC:
            raise NoSpaceError("no space left on device") from None
        raise
    return RunResult(status=report["status"], reason=report.get("reason", ""), failed_at=report.get("failed_at"),
                     kpis=dict(report["kpis"]), series=table, scenario=prepared.scenario, out=out_dir,
                     steps=report["steps"], wall_time_s=wall, loop=result.loop, arm=prepared.arm, report=report)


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
        # (an arm's FMUs under the project's fmus/arms/ by their path there)
        given = Path(sc[section]["fmu"])
        try:
            inside = str(path.relative_to(scn.project_fmus(sc["simulation"]["fmi"]).resolve()))
        except ValueError:
            inside = None
        bare = len(given.parts) == 1
        resolved[section] = dict(sc[section], fmu=inside or (path.name if bare else str(path)))
    return resolved


def begin(prepared, out_dir):
    """Before the simulation: out_dir made, a CSV reference copied in, scenario.toml written (a run
    that fails keeps them)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    sc = prepared.scenario
    if sc["reference"]["type"] == "csv":  # the run folder carries its own copy of the table
        src = Path(sc["reference"]["path"])
        src = src if src.is_absolute() else prepared.base_dir / src
        if src.resolve() != (out_dir / "reference.csv").resolve():
            shutil.copyfile(src, out_dir / "reference.csv")
    _atomic_write(out_dir / "scenario.toml", scn.dump(recorded(sc, prepared.fmus)))


def write(prepared, result, table, out_dir, decimation, begun=False):
    """Step three: timeseries.csv (every decimation-th row and the last) and kpis.json of a simulated
    run, with scenario.toml unless `begin` wrote it (begun); returns kpis.json's dict. A guarded
    singularity fails an ok run here where [simulation] on_singular = "fail"."""
    sc, out_dir = prepared.scenario, Path(out_dir)
    if not begun:
        begin(prepared, out_dir)
    write_csv(out_dir / "timeseries.csv", table, decimation)
    if result.status == "ok" and sc["simulation"]["on_singular"] == "fail":
        _fail_on_guard(result, table)
    report = {"status": result.status}
    if result.status != "ok":
        report["reason"] = result.reason
        report["failed_at"] = result.failed_at
    report["name"] = sc.get("name", "")
    report["steps"] = max(len(table["time"]) - 1, 0)
    report["kpis"] = compute_kpis(table, prepared.arm, sc["reference"].get("type", schema.default_type("reference")))
    report["singular_fraction"] = (float(np.mean(table["singular"][table["singular"] >= 0]))
                                   if "singular" in table and (table["singular"] >= 0).any() else None)
    report["arm"] = prepared.arm.name
    # not in kpis.json: the wall time and the loop (the files of two identical runs are identical,
    # whichever loop ran)
    _atomic_write(out_dir / "kpis.json", json.dumps(report, indent=2, allow_nan=False) + "\n")
    return report
