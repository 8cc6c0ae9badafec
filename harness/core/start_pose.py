"""The tool pose of a spatial arm's start, read from its plant FMU through FMI.

A problem defined relative to the start (harness.core.pose_signals: `pose_move`,
`pose_circle_start`) serves every arm; its absolute targets are the start's tool
pose moved. The pose is the plant FMU's own outputs x, y, z, qw..qz after
initialization at the scenario's [plant] values, so the harness computes no
kinematics of its own.
"""

import itertools

from ..cosim import fmi
from . import pose_kpis, schema
from .signals import SignalError

_names = itertools.count()


def of(plant_fmu, plant):
    """(p [m] 3-tuple, q (w, x, y, z)) of the tool at the start of a resolved [plant] table; SignalError
    in one line where the plant refuses the start."""
    try:
        with fmi.Instance(plant_fmu, "start_pose_%d" % next(_names)) as instance:
            instance.set_values(schema.fmu_parameters("plant", plant))
            instance.initialize(0.0)
            instance.exit_initialization()
            values = instance.get_reals(list(pose_kpis.POSE))
    except fmi.FmuError as exc:
        raise SignalError("[reference] is relative to the start, and the plant %s refused its start: %s"
                          % (plant_fmu.name, exc)) from None
    return tuple(values[:3]), tuple(values[3:])
