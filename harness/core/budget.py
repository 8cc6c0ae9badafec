"""A run's size, estimated before it runs, and the limits past which it is refused in one line.

A run holds its whole record in memory (harness.cosim.master: (steps + 1) rows of
float64 columns, and the Boolean record of int8), then writes every decimation-th
row as CSV text (harness.core.run.write_csv); the plant integrates each step in
ceil(step / max_step) RK4 substeps (an upper bound of the plant's count, which
leaves out an exact multiple rounded up by one ulp). The limits
(docs/scenarios.md, "Limits"):

* memory: MEMORY_FRACTION of the machine's physical memory, or the environment
  variable ARMCOSIM_MAX_MEMORY (bytes);
* substeps: MAX_SUBSTEPS, or ARMCOSIM_MAX_SUBSTEPS;
* disk: the free space of the folder the CSV goes to (a campaign's: the sum of its runs).

harness.core.run.resolve_scenario checks memory and substeps (so `run`, `export-ssp`,
`tune` and every run of a campaign are checked before anything runs),
harness.core.run.execute the run's disk, harness.studies.campaign_run the campaign's.
"""

import dataclasses
import math
import os
import shutil
import tempfile
from pathlib import Path

from . import arms, scenario as scn, schema, signals
from .arms import measured
from ..cosim.model_info import ModelInfo
from .schema import as_toml

MEMORY_FRACTION = 0.25
MEMORY_ENV = "ARMCOSIM_MAX_MEMORY"
MAX_SUBSTEPS = 1e10
SUBSTEPS_ENV = "ARMCOSIM_MAX_SUBSTEPS"
# A stored value's shortest round-trip repr and its comma, at most: "-1.2345678901234567e-308,".
CSV_VALUE_BYTES = 25
CSV_NAME_BYTES = 16   # a column name and its comma in the header, at most
# Memory of one stored value while write_csv builds its text: a Python float in a list, its text in
# the row's line, in the joined file and in the encoded bytes (an upper bound of what tracemalloc sees).
CSV_TEXT_BYTES = 128
# Full-rate float64 arrays besides the record: two time axes, the signals before they are copied
# into the record, and the KPIs' temporaries (harness.core.kpis), at most.
WORK_ARRAYS = 32
GIB = 2.0 ** 30


class LimitError(ValueError):
    """A limit given in the environment is not a positive number."""


@dataclasses.dataclass(frozen=True)
class Estimate:
    """What a run needs: its steps, its record [bytes], its CSV [rows, columns, bytes], its substeps."""

    steps: int
    real_columns: int
    bool_columns: int
    stored_rows: int
    csv_columns: int
    substeps_per_step: float = 1.0

    @property
    def rows(self):
        return self.steps + 1

    @property
    def record_bytes(self):
        """The master's record and Boolean record (Result.record.nbytes + Result.bool_record.nbytes)."""
        return self.rows * (8 * self.real_columns + self.bool_columns)

    @property
    def full_rate_bytes(self):
        """The record and the other full-rate arrays: what only a shorter run or a longer step makes smaller."""
        # in floats: a span of 1e308 steps is inf bytes, not an OverflowError
        return float(self.rows) * (8 * self.real_columns + self.bool_columns + 8 * WORK_ARRAYS)

    @property
    def memory_bytes(self):
        """The run's memory, at most: full-rate arrays and the stored CSV's text before it is written."""
        return self.full_rate_bytes + float(self.stored_rows) * self.csv_columns * CSV_TEXT_BYTES

    @property
    def csv_bytes(self):
        """timeseries.csv's size on disk, at most."""
        return self.csv_columns * CSV_NAME_BYTES + float(self.stored_rows) * self.csv_columns * CSV_VALUE_BYTES

    @property
    def substeps(self):
        return float(self.steps) * self.substeps_per_step


def stored_rows(steps, decimation):
    """Rows of timeseries.csv: 0, d, 2d, ... and always the last (harness.core.run.write_csv)."""
    rows = steps + 1
    return -(-rows // decimation) + (1 if (rows - 1) % decimation else 0)


def real_columns(arm, plant, controller, noisy, *devices):
    """The record's float64 columns: the FMUs' Real outputs (plant, controller, the sensor's and actuator's
    if any), the arm's reference signals and the disturbance signals, and one column per noisy measurement
    (harness.core.closed_loop, harness.cosim.plan)."""
    links = len(plant.torques("input"))
    return sum(len(info.named("output", "Real")) for info in (plant, controller) + devices) \
        + len(arm.reference_columns) + links + noisy


def bool_columns(plant, controller, *devices):
    """The Boolean record's int8 columns: the FMUs' Boolean outputs."""
    return sum(len(info.named("output", "Boolean")) for info in (plant, controller) + devices)


def csv_columns(arm, plant, controller, *devices):
    """timeseries.csv's columns, at most: time, the FMUs' outputs, the arm's reference columns (x_ref and
    y_ref; a spatial arm's pose), the disturbance torques, the joint-limit flag (harness.core.run.assemble)."""
    links = len(plant.torques("input"))
    written = sum(1 for c in arm.base_columns() if c.endswith("_ref")) + len(arm.limit_columns())
    return 1 + sum(len(info.named("output")) for info in (plant, controller) + devices) + written + links


def estimate(sc, infos, decimation=None):
    """The Estimate of a resolved scenario whose FMUs' ModelInfo are infos {"plant": ..., "controller": ...,
    and "sensor", "actuator" where the scenario has them}."""
    sim, plant, controller = sc["simulation"], infos["plant"], infos["controller"]
    devices = tuple(infos[section] for section in schema.DEVICES if section in infos)
    links = len(plant.torques("input"))
    try:
        noisy = sum(1 for channel in signals.noise_std(sc["noise"]) if channel in measured(links))
    except signals.SignalError:
        noisy = 2 * links
    steps = scn.n_steps(sim)
    max_step = sc["plant"].get("max_step")
    per_step = 1.0
    if schema.is_number(max_step) and max_step > 0:
        ratio = sim["step"] / max_step
        per_step = float(max(1, math.ceil(ratio))) if math.isfinite(ratio) else math.inf
    arm = arms.describe(sc)
    return Estimate(steps, real_columns(arm, plant, controller, noisy, *devices),
                    bool_columns(plant, controller, *devices),
                    stored_rows(steps, decimation or sim["decimation"]), csv_columns(arm, plant, controller, *devices),
                    per_step)


def physical_memory():
    """The machine's physical memory [bytes]."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        import psutil

        return psutil.virtual_memory().total


def _from_env(name, what):
    """A positive number from the environment variable name, or None if it is not set; else LimitError."""
    text = os.environ.get(name, "").strip()
    if not text:
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise LimitError("%s = %r must be a positive number (%s)" % (name, text, what))
    return value


def memory_limit():
    """(bytes, how the limit was chosen) of a run's memory."""
    given = _from_env(MEMORY_ENV, "the largest memory a run may need, in bytes")
    if given is not None:
        return given, "set by %s" % MEMORY_ENV
    return MEMORY_FRACTION * physical_memory(), "a quarter of this machine's memory; %s sets another" % MEMORY_ENV


def substep_limit():
    """(count, how the limit was chosen) of a run's plant substeps."""
    given = _from_env(SUBSTEPS_ENV, "the most RK4 substeps a run's plant may take")
    if given is not None:
        return given, "set by %s" % SUBSTEPS_ENV
    return MAX_SUBSTEPS, "days of CPU; %s sets another" % SUBSTEPS_ENV


def size(n_bytes):
    """A size for a message: '1.2e+306 bytes', or '3.1e+09 bytes (2.9 GiB)'."""
    text = "%.2g bytes" % n_bytes
    return text + (" (%.1f GiB)" % (n_bytes / GIB) if 1e8 <= n_bytes < 1e18 else "")


def memory_problem(sc, est):
    """The refusal of a run whose memory is over the limit, as one line; None if it fits."""
    limit, how = memory_limit()
    if est.memory_bytes <= limit:
        return None
    sim = sc["simulation"]
    over = "over the limit of %s (%s)" % ("%.1f GiB" % (limit / GIB) if limit >= GIB / 10 else size(limit), how)
    if est.full_rate_bytes > limit:
        # the span is too long if it would be so at the default step too; else the step is too short
        key = "stop" if est.full_rate_bytes * sim["step"] / scn.SIMULATION["step"] > limit else "step"
        return ("[simulation] %s = %s: the run would take %.3g steps, whose record needs %s of memory, %s; "
                "shorten stop, or raise the step" % (key, as_toml(sim[key]), est.steps, size(est.memory_bytes), over))
    return ("[simulation] decimation = %d: the run would take %.3g steps and store %.3g rows, whose record and "
            "CSV text need %s of memory, %s; raise decimation, shorten stop, or raise the step"
            % (sim["decimation"], est.steps, est.stored_rows, size(est.memory_bytes), over))


def substeps_problem(sc, est):
    """The refusal of a run whose plant would take too many RK4 substeps, as one line; None if it may."""
    limit, how = substep_limit()
    if est.substeps <= limit:
        return None
    return ("[plant] max_step = %s: the run would take %.3g steps of %.3g RK4 substeps each, %.3g substeps, "
            "over the limit of %.3g (%s); raise max_step, or shorten stop"
            % (as_toml(sc["plant"]["max_step"]), est.steps, est.substeps_per_step, est.substeps, limit, how))


def problem(sc, infos):
    """The first limit a resolved scenario is over (memory, then substeps), as one line; None if none."""
    try:
        est = estimate(sc, infos)
        return memory_problem(sc, est) or substeps_problem(sc, est)
    except LimitError as exc:
        return str(exc)


def free_space(folder):
    """Free bytes of the file system of folder (of its nearest existing ancestor if it does not exist)."""
    path = Path(folder).resolve()
    while not path.exists() and path.parent != path:
        path = path.parent
    return shutil.disk_usage(path).free


def disk_problem(sc, infos, folder, store_decimation=None):
    """The refusal of a run whose timeseries.csv would not fit folder's free space, as one line; None if it fits.

    store_decimation: a campaign's, which replaces the scenario's [simulation] decimation.
    """
    est = estimate(sc, infos, store_decimation)
    free = free_space(folder)
    if est.csv_bytes <= free:
        return None
    name = "store_decimation" if store_decimation else "decimation"
    key = ("store_decimation = %d" % store_decimation if store_decimation
           else "[simulation] decimation = %d" % sc["simulation"]["decimation"])
    return ("%s: the run would store %.3g rows x %d columns, up to %s of timeseries.csv, more than the %s "
            "free in %s; raise %s, shorten stop, or free space"
            % (key, est.stored_rows, est.csv_columns, size(est.csv_bytes), size(free), folder,
               name))


def campaign_bytes(tasks, blobs):
    """The time series a campaign's runs (harness.studies.campaign tasks) would store [bytes], at most.

    blobs: sha256 -> bytes of the files the tasks name (their FMUs read from a scratch copy).
    """
    columns = {}
    total = 0
    with tempfile.TemporaryDirectory(prefix="budget-") as scratch:
        for task in tasks:
            sc, files = task["scenario"], task["files"]
            arm = arms.describe(sc)
            shas = tuple(files[sc[section]["fmu"]] for section in ("plant", "controller") + schema.DEVICES
                         if section in sc)
            pair = (arm.name,) + shas
            if pair not in columns:
                infos = []
                for sha in shas:
                    path = Path(scratch) / (sha + ".fmu")
                    if not path.is_file():
                        path.write_bytes(blobs[sha])
                    infos.append(ModelInfo.of(path))
                columns[pair] = csv_columns(arm, *infos)
            rows = stored_rows(task["steps"], task["store_decimation"])
            total += columns[pair] * (CSV_NAME_BYTES + rows * CSV_VALUE_BYTES)
    return total


def campaign_disk_problem(tasks, blobs, folder):
    """The refusal of a campaign whose runs' time series would not fit folder's free space; None if they fit."""
    if not tasks:
        return None
    need = campaign_bytes(tasks, blobs)
    free = free_space(folder)
    if need <= free:
        return None
    return ("the campaign's %d run(s) to run would store up to %s of time series, more than the %s free in %s; "
            "raise store_decimation, shorten the runs, free space, or use another --out"
            % (len(tasks), size(need), size(free), folder))


__all__ = ["Estimate", "LimitError", "MAX_SUBSTEPS", "MEMORY_ENV", "MEMORY_FRACTION", "SUBSTEPS_ENV",
           "campaign_bytes", "campaign_disk_problem", "disk_problem", "estimate", "free_space",
           "memory_limit", "physical_memory", "problem", "stored_rows", "substep_limit"]
