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
(`PlanarArm`) and the spatial chain (`SpatialArm`, the UR5). A third arm is a
new description, not new branches.
"""

import dataclasses

from . import kpis, pose_kpis, pose_signals, schema, signals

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
        torques, trailing plant outputs, then the devices' (sections: those the scenario has)."""
        return (self.base_columns() + tuple("tau_d%d" % i for i in range(1, self.joints + 1))
                + self.trailing_plant_columns() + device_columns(self.joints, sections))

    # --- the scenario --------------------------------------------------------------------

    def refusal(self, controller_type):
        """Why a controller type has no FMU for this arm (one line), or None if it has one."""
        raise NotImplementedError

    def devices_refusal(self, sections):
        """Why the scenario's [sensor] / [actuator] cannot be (one line), or None."""
        return None

    def joint_problem(self, scenario):
        """A key of the scenario naming a joint this arm does not have, as one line; or None."""
        raise NotImplementedError

    def plant_table(self, plant):
        """[plant] with its structural keys first and its FMU filled in (ArmError: a key of another arm)."""
        raise NotImplementedError

    def given(self):
        """What set the joint count, as the joint-count mismatch message says it."""
        return None

    def reference(self, table, t, base_dir):
        """The [reference] on the time grid t: an object with columns() {input name: array}."""
        raise NotImplementedError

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
    """A spatial chain of revolute joints (the UR5): its tool pose and the task-space laws."""

    family: str = "spatial"

    def base_columns(self):
        return ("time",) + measured(self.joints) + POSE + tuple(c + "_ref" for c in POSE) + torques(self.joints)

    def plant_columns(self):
        return measured(self.joints) + POSE + self.trailing_plant_columns()

    def trailing_plant_columns(self):
        return tuple("joint%d_%s" % (i, c) for i in range(1, self.joints + 1) for c in "xyz")

    def refusal(self, controller_type):
        if controller_type in self.controller_fmus:
            return None
        return ("[controller] type = %s has no UR5 FMU: %s (UR5 controllers: %s)"
                % (schema.as_toml(controller_type), _NOT_SPATIAL[controller_type], ", ".join(self.controller_fmus)))

    def devices_refusal(self, sections):
        if sections:
            return "[%s]: the UR5 has no encoder or actuator FMU; leave [sensor] and [actuator] out" % sections[0]
        return None

    def joint_problem(self, scenario):
        return schema.ur5_problem(scenario)

    def plant_table(self, plant):
        if "links" in plant:
            raise ArmError("[plant] links = %s: `links` is the planar arm's; the UR5 (model = \"%s\") has %d joints"
                           % (schema.as_toml(plant["links"]), self.name, self.joints))
        return dict({"fmu": plant.get("fmu", self.plant_fmu), "model": self.name},
                    **{k: v for k, v in plant.items() if k not in ("fmu", "model")})

    def given(self):
        return '[plant] model = "ur5" (%d joints)' % self.joints

    def reference(self, table, t, base_dir):
        return pose_signals.reference(table, t)

    def check_reachable(self, ref, plant, t):
        """The UR5 FMU's own guard refuses an unreachable pose (harness.core.pose_signals)."""

    def kpi_names(self, applied=False):
        return pose_kpis.NAMES

    def compute_kpis(self, table, problem):
        if len(table["time"]) < 2:
            return {name: None for name in pose_kpis.NAMES}
        return pose_kpis.compute(table, problem)

    def summary(self, k):
        return pose_kpis.line(k)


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


# the UR5's task-space laws under the planar ones' names, so the tables line up
UR5 = SpatialArm(name="ur5", joints=schema.UR5_JOINTS, plant_fmu="Ur5.fmu",
                 controller_fmus={"cv_smc": "QuatSmc.fmu", "rv_smc": "RvSmc6.fmu"}, device_fmus={},
                 reference_fmu=POSE_TRAJECTORY_FMU, reference_columns=POSE_REFERENCE)
ARMS = {arm.name: arm for arm in (planar(2), planar(3), UR5)}
# the built-in matrices' arms (harness.core.thesis, harness.core.ur5_study)
MATRIX_ARMS = {"thesis": "planar2", "spatial": "ur5"}


def describe(scenario):
    """The Arm of a scenario (given or resolved) or of a saved run's scenario.toml: by its [arm] name
    where it has one, else from its [plant] (`model`, `links`); ArmError in one line."""
    scenario = scenario or {}
    plant = scenario.get("plant") or {}
    if plant.get("model") == "ur5":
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
    problem = None if recorded is None else schema.key_problem("arm", "name", recorded, schema.Choice(tuple(ARMS)))
    if problem:
        raise ArmError(problem)
    if recorded is not None and recorded != chosen.name:
        raise ArmError("[arm] name = %s, but [plant] gives the %s arm (%s); leave [arm] out, the harness writes it"
                       % (schema.as_toml(recorded), chosen.name, ", ".join(sorted(ARMS))))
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
