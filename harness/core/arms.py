"""The arms a scenario can run, each described once: everything that differs between arms.

`describe(scenario)` is the one place that tells which arm a scenario, a run
or a saved run folder is (tests/test_layout.py holds every other module to
it). It reads the `[arm]` table a resolved scenario carries (`name`, written
by harness.core.scenario.resolve into every scenario.toml; kpis.json has it as
"arm"); a scenario as given, or a run folder saved before runs recorded their
arm, is described from its `[plant]`: `model = "ur5"` the UR5, else `links`
(2 by default) the planar arm of that many links. `[plant] model` and `links`
stay the input that chooses the arm; `[arm]` records the choice, and a given
one must agree with `[plant]` (docs/scenarios.md, "[arm]").

Two families implement one interface: the planar chain of 2 or 3 links
(`PlanarArm`) and the spatial chain (`SpatialArm`): the UR5 with its own FMUs,
and any serial arm from a chain table (`ChainArm`: `[plant] arm = NAME`, one of
the built-in tables of harness/fmus/arm_tables, or `[plant] urdf = FILE`; its
FMUs are built once per table, docs/arms.md). A third arm is a new
description, not new branches.
"""

import dataclasses
import functools
import math
from pathlib import Path

from ..fmus import arm_tables, build
from . import joint_limits, kpis, pose_kpis, pose_signals, schema, signals

TRAJECTORY_FMU = "Trajectory.fmu"
POSE_TRAJECTORY_FMU = "PoseTrajectory.fmu"   # the spatial arms': tool poses
# The planar controllers' reference inputs: the TCP's position, velocity and acceleration [m, m/s, m/s2].
REFERENCE = ("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")
POSE = pose_kpis.POSE   # the spatial plant's tool pose outputs: x, y, z, qw..qz [m, 1]
# The spatial controllers' reference inputs (controller_fmus/pose_references.py, SPATIAL_SIGNALS).
POSE_REFERENCE = tuple("%s%s_ref" % (p, c) for p in ("", "v", "a") for c in "xyz") + \
    tuple("q%s_ref" % c for c in "wxyz") + tuple("%s%s_ref" % (p, c) for p in ("w", "aw") for c in "xyz")
CONTROLLER_TYPES = ("cv_smc", "rv_smc", "sfc", "pid")

# Why the joint-space laws have no FMU for a redundant arm (README, "The 3-link arm").
_NOT_REDUNDANT = {
    "sfc": "it feedback-linearises the joint coordinates of a unique inverse kinematics, which a redundant arm "
           "does not have",
    "pid": "it controls joint angles from a unique inverse kinematics, which a redundant arm does not have"}
# Why they have none for the UR5 (docs/scenarios.md, "The UR5").
_NOT_SPATIAL = {
    "sfc": "it feedback-linearises the joint coordinates of a unique inverse kinematics, and the 6-joint arm's "
           "analytic one has up to eight branches; the UR5 study is of task-space laws",
    "pid": "it controls joint angles from a unique inverse kinematics, and the 6-joint arm's analytic one has "
           "up to eight branches; the UR5 study is of task-space laws"}


def measured(joints=2):
    """The plant outputs the controller measures: theta1..thetaN [rad], omega1..omegaN [rad/s]."""
    return tuple("theta%d" % i for i in range(1, joints + 1)) + tuple("omega%d" % i for i in range(1, joints + 1))


def torques(joints=2):
    """tau1..tauN, the controller's torque outputs and the plant's inputs [N.m]."""
    return tuple("tau%d" % i for i in range(1, joints + 1))


def device_columns(joints, sections=schema.DEVICES):
    """The columns a scenario's devices add to timeseries.csv, after the others: with a sensor, the
    controller's inputs as it measured them; with an actuator, the applied torques and `saturated`."""
    columns = ()
    if "sensor" in sections:
        columns += tuple(m + "_meas" for m in measured(joints))
    if "actuator" in sections:
        columns += tuple("tau_act%d" % i for i in range(1, joints + 1)) + ("saturated",)
    return columns


class ArmError(ValueError):
    """The scenario's [plant] or [arm] names no arm the harness has, or they disagree; one line."""


@dataclasses.dataclass(frozen=True)
class Arm:
    """What differs between arms. Subclasses: PlanarArm, SpatialArm.

    name: the `[arm] name` a resolved scenario records; joints: the joint count; plant_fmu,
    controller_fmus {type: file}, device_fmus {section: file} ({}: no devices): the project's FMUs;
    reference_fmu, reference_columns: the reference source FMU and the controller's reference inputs;
    family: "planar" (drawn in its plane) or "spatial" (drawn in 3-D; its task a tool pose).
    """

    name: str
    joints: int
    plant_fmu: str
    controller_fmus: dict
    device_fmus: dict
    reference_fmu: str
    reference_columns: tuple
    self_motion: str = None   # the joint whose range measures the self-motion of a redundant arm
    family: str = "planar"

    @property
    def three_d(self):
        """Whether the arm is drawn in 3-D (harness.report.arm3d) rather than in its plane (harness.report.arm)."""
        return self.family == "spatial"

    def record(self):
        """The `[arm]` table of a resolved scenario (and kpis.json's "arm")."""
        return {"name": self.name}

    def pick(self, **by_family):
        """The value of by_family for this arm's family (keys "planar", "spatial")."""
        return by_family[self.family]

    # --- the time series ----------------------------------------------------------------

    def base_columns(self):
        """The first columns of timeseries.csv, in order (a controller's other outputs follow)."""
        raise NotImplementedError

    def plant_columns(self):
        """The base columns read from the plant (the others from the controller)."""
        raise NotImplementedError

    def trailing_plant_columns(self):
        """Plant outputs written after the controller's outputs and the disturbances (for drawing)."""
        return ()

    def columns(self, sections=()):
        """The columns of a run's table that the arm fixes, in order: base columns, the disturbance
        torques, trailing plant outputs, the devices' (sections: those the scenario has), then the
        joint-limit flag."""
        return (self.base_columns() + tuple("tau_d%d" % i for i in range(1, self.joints + 1))
                + self.trailing_plant_columns() + device_columns(self.joints, sections) + self.limit_columns())

    # --- the scenario --------------------------------------------------------------------

    def refusal(self, controller_type):
        """Why a controller type has no FMU for this arm (one line), or None if it has one."""
        raise NotImplementedError

    def devices_refusal(self, sections):
        """Why the scenario's [sensor] / [actuator] cannot be (one line), or None."""
        return None

    def hardware(self, preset):
        """A [hardware] preset's {section: keys} for this arm (schema.HARDWARE_PRESETS)."""
        return preset

    def knows_delay(self):
        """Whether the arm's sliding-mode controllers take the encoder's loop delay (`delay`)."""
        return True

    def joint_problem(self, scenario):
        """A key of the scenario naming a joint this arm does not have, as one line; or None."""
        raise NotImplementedError

    def plant_table(self, plant):
        """[plant] with its structural keys first and its FMU filled in (ArmError: a key of another arm)."""
        raise NotImplementedError

    def given(self):
        """What set the joint count, as the joint-count mismatch message says it."""
        return None

    def ensure_built(self, fmi=2, out=None):
        """Build the arm's FMUs of FMI version fmi (2 or 3) where they are not current; the project's
        own arms are built by `python -m harness build`."""

    def limit_columns(self):
        """Columns after every other of timeseries.csv: the joint-limit flag (harness.core.joint_limits)."""
        return ()

    def limit_table(self, table):
        """{limit column: array} of a run's table (limit_columns)."""
        return {}

    def reference(self, table, t, base_dir):
        """The [reference] on the time grid t: an object with columns() {input name: array}."""
        raise NotImplementedError

    def absolute_reference(self, table, start):
        """The [reference] table with a problem relative to the start made absolute; start() gives the
        start's tool pose (harness.core.start_pose). The planar references are all absolute."""
        return table

    def home_plant(self, plant):
        """The resolved [plant] table at the pose a relative problem is defined from: the arm's home
        where it has one (a built-in chain arm's), else the scenario's start."""
        return plant

    def check_reachable(self, ref, plant, t):
        """SignalError if the reference leaves what the arm (its resolved [plant]) can reach, before the run."""
        raise NotImplementedError

    # --- KPIs --------------------------------------------------------------------------

    def kpi_names(self, applied=False):
        """The names of kpis.json's "kpis" (applied: with an actuator)."""
        raise NotImplementedError

    def compute_kpis(self, table, problem):
        """The KPIs of a full-rate table; problem "regulation", "tracking" or None (kpis.problem_of)."""
        raise NotImplementedError

    def summary(self, k):
        """The KPIs of `python -m harness run`'s line, as text."""
        raise NotImplementedError


@dataclasses.dataclass(frozen=True)
class PlanarArm(Arm):
    """The planar chain of 2 or 3 links, the thesis's arm and its redundant extension."""

    def base_columns(self):
        return ("time",) + measured(self.joints) + ("x", "y", "x_ref", "y_ref") + torques(self.joints)

    def plant_columns(self):
        return measured(self.joints) + ("x", "y")

    def refusal(self, controller_type):
        if controller_type in self.controller_fmus:
            return None
        return ("[controller] type = %s has no %d-link FMU: %s (%d-link controllers: %s)"
                % (schema.as_toml(controller_type), self.joints, _NOT_REDUNDANT[controller_type], self.joints,
                   ", ".join(self.controller_fmus)))

    def joint_problem(self, scenario):
        return schema.joint_problem(scenario, self.joints)

    def plant_table(self, plant):
        # a planar scenario's resolved table is what it was before the UR5: `model` only where it is given
        head = {"fmu": plant.get("fmu", self.plant_fmu), "links": self.joints}
        if "model" in plant:
            head["model"] = plant["model"]
        return dict(head, **{k: v for k, v in plant.items() if k not in ("fmu", "links", "model")})

    def reference(self, table, t, base_dir):
        return signals.reference(table, t, base_dir)

    def check_reachable(self, ref, plant, t):
        """SignalError if the reference leaves the arm's workspace (harness.core.signals.check_reachable)."""
        signals.check_reachable(ref, [plant["l%d" % i] for i in range(1, self.joints + 1)], t)

    def kpi_names(self, applied=False):
        return kpis.NAMES + (kpis.COMMAND if applied else ())

    def compute_kpis(self, table, problem):
        commands = [table[name] for name in torques(self.joints)]
        applied = [table["tau_act%d" % i] for i in range(1, self.joints + 1) if "tau_act%d" % i in table]
        if len(table["time"]) < 2:
            return {name: None for name in self.kpi_names(bool(applied))}
        # with an actuator the torque KPIs are of the torque the arm felt, the command's variation beside them
        return kpis.compute(table["time"], table["x"], table["y"], table["x_ref"], table["y_ref"],
                            *(applied or commands), problem=problem, saturated=table.get("saturated"),
                            commands=commands if applied else None)

    def summary(self, k):
        return ("int_avg_error %.4g m.s, max_uinf %.4g N.m, final_error %.3g m"
                % (k["int_avg_error"], k["max_uinf"], k["final_error"]))


@dataclasses.dataclass(frozen=True)
class SpatialArm(Arm):
    """A spatial serial chain (the UR5): its tool pose and the task-space laws.

    table: its chain table (plant_fmu/chain_table.py; the joints' names and limits, the reach), None
    where the harness has none; title: how messages name it.
    """

    family: str = "spatial"
    table: dict = dataclasses.field(default=None, compare=False, hash=False, repr=False)
    title: str = "the UR5"
    home: tuple = None   # [rad or m] a built-in arm's documented start (HOMES), None: the scenario's

    def base_columns(self):
        return ("time",) + measured(self.joints) + POSE + tuple(c + "_ref" for c in POSE) + torques(self.joints)

    def plant_columns(self):
        return measured(self.joints) + POSE + self.trailing_plant_columns()

    def trailing_plant_columns(self):
        return tuple("joint%d_%s" % (i, c) for i in range(1, self.joints + 1) for c in "xyz")

    def limit_columns(self):
        return joint_limits.COLUMNS if self.table is not None else ()

    def limit_table(self, table):
        return joint_limits.flag_column(table, self.table) if self.table is not None else {}

    def refusal(self, controller_type):
        if controller_type in self.controller_fmus:
            return None
        reason = self.refused.get(controller_type) or _NOT_SPATIAL[controller_type]
        return ("[controller] type = %s has no %s FMU: %s (%s controllers: %s)"
                % (schema.as_toml(controller_type), self.label(), reason, self.label(),
                   ", ".join(self.controller_fmus)))

    @property
    def refused(self):
        return {}

    def label(self):
        return "UR5" if self.name == "ur5" else self.name

    def knows_delay(self):
        return False

    def devices_refusal(self, sections):
        if sections and not self.device_fmus:
            return ("[%s]: %s has no encoder or actuator FMU of its %d joints (the project builds them for %s "
                    "joints); leave [sensor] and [actuator] out"
                    % (sections[0], self.title, self.joints, ", ".join(map(str, sorted(DEVICE_JOINTS)))))
        return None

    def hardware(self, preset):
        """A [hardware] preset's tables for this arm: its actuator's torque limit the arm's own effort
        limit per joint (a lab's 5 N.m motor cannot hold a UR10 against gravity), and no controller
        `delay` (the spatial laws have no delay compensation)."""
        out = {section: dict(keys) for section, keys in preset.items()}
        if "actuator" in out and self.table is not None:
            out["actuator"].pop("tau_max", None)
            out["actuator"].update({"tau_max%d" % k: float(j["effort"]) for k, j in
                                    enumerate(self.table["joints"], 1) if j["effort"]})
        return out

    def joint_problem(self, scenario):
        return schema.spatial_joint_problem(scenario, self.joints, self.title, self.source())

    def source(self):
        return "plant_fmu/ur5_model.py"

    def plant_table(self, plant):
        if "links" in plant:
            raise ArmError("[plant] links = %s: `links` is the planar arm's; the UR5 (model = \"%s\") has %d joints"
                           % (schema.as_toml(plant["links"]), self.name, self.joints))
        out = dict({"fmu": plant.get("fmu", self.plant_fmu), "model": self.name},
                   **{k: v for k, v in plant.items() if k not in ("fmu", "model", "arm")})
        if "arm" in plant:   # `arm = "ur5"` starts at its home, as every built-in arm (model = "ur5" at 0)
            out.update({k: v for k, v in self.home_start().items() if k not in out})
        return out

    def home_start(self):
        """{theta<k>_0: the home's value} ({} for an arm without a home)."""
        return {"theta%d_0" % k: value for k, value in enumerate(self.home or (), 1)}

    def home_plant(self, plant):
        return dict(plant, **self.home_start())

    def given(self):
        return '[plant] model = "ur5" (%d joints)' % self.joints

    def reference(self, table, t, base_dir):
        return pose_signals.reference(table, t)

    def absolute_reference(self, table, start):
        return pose_signals.absolute(table, start)

    def check_reachable(self, ref, plant, t):
        """A reference point beyond the arm's reach bound, refused before the run (the controllers'
        guard computes the same bound, controller_fmus/laws_spatial.py's reach)."""
        if self.table is not None:
            pose_signals.check_reach(ref, *reach(self.table), self.title, t)

    def kpi_names(self, applied=False):
        return pose_kpis.NAMES + (joint_limits.NAMES if self.table is not None else ())

    def compute_kpis(self, table, problem):
        if len(table["time"]) < 2:
            return {name: None for name in self.kpi_names()}
        out = pose_kpis.compute(table, problem, self.joints)
        if self.table is not None:
            out.update(joint_limits.kpis(table, self.table))
        return out

    def summary(self, k):
        return pose_kpis.line(k) + (joint_limits.line(k, self.table) if self.table is not None else "")


@dataclasses.dataclass(frozen=True)
class ChainArm(SpatialArm):
    """A serial arm from a chain table: a built-in one (`[plant] arm = NAME`) or a URDF's
    (`[plant] urdf = FILE`, with `tool`, `base`, `locked`), its FMUs in build.arm_folder(table).

    key: the [plant] keys that chose it ({"arm": NAME} or the URDF's), as a resolved [plant] gives them.
    """

    key: dict = dataclasses.field(default=None, compare=False, hash=False, repr=False)

    @property
    def refused(self):
        skipped = build.rv_smc_skipped(self.table)
        return {"rv_smc": skipped} if skipped else {}

    def label(self):
        return TITLES.get(self.name, self.name)

    def source(self):
        return self.table["source"]

    def plant_table(self, plant):
        for key in ("links", "model"):
            if key in plant:
                raise ArmError("[plant] %s = %s: %s is chosen by %s; leave `%s` out"
                               % (key, schema.as_toml(plant[key]), self.title,
                                  ", ".join("%s = %s" % (k, schema.as_toml(v)) for k, v in self.key.items()), key))
        out = dict({"fmu": plant.get("fmu", self.plant_fmu)}, **self.key,
                   **{k: v for k, v in plant.items() if k not in ("fmu",) + CHAIN_KEYS})
        # a built-in arm starts at its home unless told
        out.update({k: v for k, v in self.home_start().items() if k not in out})
        return out

    def given(self):
        return "%s (%d joints)" % (self.title, self.joints)

    def ensure_built(self, fmi=2, out=None):
        """Build the arm's FMUs of FMI version fmi where they are not current (once per chain table)."""
        build.build_arm(self.table, versions=("%d.0" % fmi,), out=out or (lambda line: None))


# [plant] keys that choose a chain arm: a built-in table by name, or a URDF and how to read it
CHAIN_KEYS = ("arm", "urdf", "tool", "base", "locked")


def reach(table):
    """(shoulder [m], radius [m]) of a chain table: every tool point lies within radius of joint 1's
    origin, radius the sum of the offsets beyond it (and a prismatic joint's travel); the bound the
    spatial controllers' guard computes (controller_fmus/laws_spatial.py, reach)."""
    joints = table["joints"]
    radius = sum(math.sqrt(sum(v * v for v in j["xyz"])) for j in joints[1:])
    radius += math.sqrt(sum(v * v for v in table["tool"]["xyz"]))
    for j in joints:
        if j["type"] == "prismatic":
            radius += max(abs(j["lower"] or 0.0), abs(j["upper"] or 0.0)) if j["upper"] is not None else math.inf
    return tuple(joints[0]["xyz"]), radius


def planar(links):
    """The planar arm of `links` links (schema.LINKS)."""
    return PlanarArm(
        name="planar%d" % links, joints=links, plant_fmu={2: "Manipulator.fmu", 3: "Manipulator3.fmu"}[links],
        controller_fmus=({"cv_smc": "CvSmc.fmu", "rv_smc": "RvSmc.fmu", "sfc": "Sfc.fmu", "pid": "Pid.fmu"}
                         if links == 2 else {"cv_smc": "CvSmc3.fmu", "rv_smc": "RvSmc3.fmu"}),
        device_fmus={"sensor": {2: "Encoder.fmu", 3: "Encoder3.fmu"}[links],
                     "actuator": {2: "Actuator.fmu", 3: "Actuator3.fmu"}[links]},
        reference_fmu=TRAJECTORY_FMU, reference_columns=REFERENCE,
        self_motion="theta3" if links == 3 else None)


# The built-in arms' homes [rad]: the start of their study and the pose its problems are relative to,
# chosen by hand (docs/arms.md, "The built-in arms": within the joint limits with a margin, away from
# singularities along the problems' paths). The URs': the UR5 study's regulation start; the
# Panda's: its "ready" pose.
HOMES = {"ur5": (0.0, -1.2, 1.5, -math.pi / 2 - 0.3, -math.pi / 2, 0.0),
         # the UR3's (upper arm 0.24 m, forearm 0.21 m) elbow bent further: at the UR5's pose its
         # regulation's target stretches it to a singularity
         "ur3": (0.0, -1.5, 2.1, -math.pi / 2 - 0.6, -math.pi / 2, 0.0),
         "ur10": (0.0, -1.2, 1.5, -math.pi / 2 - 0.3, -math.pi / 2, 0.0),
         "panda": (0.0, -math.pi / 4, 0.0, -3.0 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)}


# the spatial arms' encoders and actuators, by joint count
DEVICE_JOINTS = {6: {"sensor": "Encoder6.fmu", "actuator": "Actuator6.fmu"},
                 7: {"sensor": "Encoder7.fmu", "actuator": "Actuator7.fmu"}}
# the UR5's task-space laws under the planar ones' names, so the tables line up
UR5 = SpatialArm(name="ur5", joints=schema.UR5_JOINTS, plant_fmu="Ur5.fmu",
                 controller_fmus={"cv_smc": "QuatSmc.fmu", "rv_smc": "RvSmc6.fmu"}, device_fmus=DEVICE_JOINTS[6],
                 reference_fmu=POSE_TRAJECTORY_FMU, reference_columns=POSE_REFERENCE,
                 table=arm_tables.load("ur5"), home=HOMES["ur5"])
ARMS = {arm.name: arm for arm in (planar(2), planar(3), UR5)}
# `[plant] arm = NAME`: the UR5 (its own FMUs, as model = "ur5") and the other built-in tables
BUILT_IN = ("ur5",) + tuple(n for n in arm_tables.names() if n != "ur5")
TITLES = {"ur3": "UR3", "ur5": "UR5", "ur10": "UR10", "panda": "Franka Emika Panda"}   # how messages name them


def chain_arm(table, key, title, home=None):
    """The ChainArm of a chain table; key: the [plant] keys that chose it; home: its home (HOMES), if any."""
    folder = build.arm_folder(table)
    n = len(table["joints"])
    controllers = {"cv_smc": "%s/%sQuatSmc.fmu" % (folder, table["name"])}
    if build.rv_smc_skipped(table) is None:
        controllers["rv_smc"] = "%s/%sRvSmc.fmu" % (folder, table["name"])
    return ChainArm(name=key.get("arm") or folder.rsplit("/", 1)[1], joints=n,
                    plant_fmu="%s/%s.fmu" % (folder, table["name"]), controller_fmus=controllers,
                    device_fmus=DEVICE_JOINTS.get(n, {}),
                    reference_fmu=POSE_TRAJECTORY_FMU, reference_columns=POSE_REFERENCE, table=table,
                    title=title, key=key, home=home)


@functools.lru_cache(maxsize=64)
def _built_in(name):
    return chain_arm(arm_tables.load(name), {"arm": name}, "the %s" % TITLES.get(name, name), HOMES.get(name))


@functools.lru_cache(maxsize=64)
def _of_urdf(path, mtime, tool, base, locked):
    from ..fmus import urdf   # yourdfpy, only where a scenario reads a URDF

    try:
        table = urdf.read(path, tool=tool, base=base, locked=dict(locked) if locked else None)
    except urdf.UrdfError as exc:
        raise ArmError("[plant] urdf = %s: %s" % (schema.as_toml(path), exc)) from None
    key = {"urdf": path}
    key.update({k: v for k, v in (("tool", tool), ("base", base)) if v is not None})
    if locked:
        key["locked"] = dict(locked)
    return chain_arm(table, key, "the arm of %s" % Path(path).name)


def chain_arms():
    """The built-in arms whose FMUs are built from their chain table (every one but the UR5, which has its own)."""
    return tuple(_built_in(name) for name in BUILT_IN if name not in ARMS)


def _chain_of(plant):
    """The ChainArm a [plant] with `arm` or `urdf` chooses, or None (ArmError: a bad key, in one line)."""
    if "arm" in plant:
        name = plant["arm"]
        problem = schema.key_problem("plant", "arm", name, schema.Choice(BUILT_IN))
        if problem:
            raise ArmError(problem + " (a URDF of your own: [plant] urdf = \"path/to/arm.urdf\")")
        for key in ("urdf", "tool", "base", "locked"):
            if key in plant:
                raise ArmError("[plant] %s: a built-in arm's table is fixed; give `urdf` instead of `arm` to read "
                               "a file your way" % key)
        return UR5 if name == "ur5" else _built_in(name)
    if "urdf" not in plant:
        stray = [k for k in ("tool", "base", "locked") if k in plant]
        if stray:
            raise ArmError("[plant] %s is read with a URDF: give [plant] urdf = \"path/to/arm.urdf\"" % stray[0])
        return None
    path = plant["urdf"]
    problem = schema.key_problem("plant", "urdf", path, schema.PATH)
    for key, kind in (("tool", schema.TEXT), ("base", schema.TEXT)):
        problem = problem or (schema.key_problem("plant", key, plant[key], kind) if key in plant else None)
    locked = plant.get("locked", {})
    if problem is None and not (isinstance(locked, dict) and all(schema.is_number(v) for v in locked.values())):
        problem = ("[plant] locked = %s must be a table of joint names and their held values [rad or m], "
                   "e.g. {panda_finger_joint1 = 0.0}" % schema.as_toml(locked))
    if problem:
        raise ArmError(problem)
    resolved = str(Path(path).expanduser().resolve())
    try:
        mtime = Path(resolved).stat().st_mtime_ns
    except OSError as exc:
        raise ArmError("[plant] urdf = %s: cannot read it (%s)" % (schema.as_toml(path), exc.strerror or exc)) from None
    return _of_urdf(resolved, mtime, plant.get("tool"), plant.get("base"),
                    tuple(sorted((k, float(v)) for k, v in locked.items())))
# the built-in matrices' arms (harness.core.thesis, harness.core.ur5_study)
MATRIX_ARMS = {"thesis": "planar2", "spatial": "ur5"}


def describe(scenario):
    """The Arm of a scenario (given or resolved) or of a saved run's scenario.toml: by its [arm] name
    where it has one, else from its [plant] (`model`, `links`); ArmError in one line."""
    scenario = scenario or {}
    plant = scenario.get("plant") or {}
    chained = _chain_of(plant) if isinstance(plant, dict) else None
    if chained is not None:
        chosen = chained
    elif plant.get("model") == "ur5":
        chosen = UR5
    else:
        links = plant.get("links", schema.LINKS[0])
        chosen = ARMS.get("planar%d" % links) if schema.is_integer(links) else None
        if chosen is None:
            raise ArmError(schema.key_problem("plant", "links", links, schema.PLANT["links"])
                           or "[plant] links = %s: no such arm" % schema.as_toml(links))
    table = scenario.get("arm") or {}
    if not isinstance(table, dict) or set(table) - {"name"}:
        raise ArmError("[arm] has one key, name (the harness writes it); got %s" % schema.as_toml(table))
    recorded = table.get("name")
    names = tuple(ARMS) + tuple(n for n in BUILT_IN if n not in ARMS) + ((chosen.name,) if chained else ())
    problem = None if recorded is None else schema.key_problem("arm", "name", recorded, schema.Choice(names))
    if problem:
        raise ArmError(problem)
    if recorded is not None and recorded != chosen.name:
        raise ArmError("[arm] name = %s, but [plant] gives the %s arm (%s); leave [arm] out, the harness writes it"
                       % (schema.as_toml(recorded), chosen.name, ", ".join(sorted(names))))
    return chosen


def of_run(scenario):
    """The Arm of a saved run's scenario.toml (describe), or None where it names no arm the harness has
    (a folder from elsewhere: the report leaves such a run out of the arms' sections)."""
    try:
        return describe(scenario)
    except ArmError:
        return None


def of_matrix(matrix):
    """The Arm of a built-in matrix ("thesis", "spatial"; None: the thesis's)."""
    return ARMS[MATRIX_ARMS[matrix or "thesis"]]
