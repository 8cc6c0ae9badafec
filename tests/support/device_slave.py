"""An Encoder or Actuator FMU of either FMI version, initialized with Integer and String parameters,
for tests/plant/test_encoder.py and test_actuator.py."""

from support.fmu3_slave import DISCARD, Slave3
from support.fmu_slave import Slave


def make(version, dirs, identifier, strings=None, params=None, ints=None, initialize=True):
    """An instance of `identifier` (FMI `version` 2 or 3) with the parameters set in initialization."""
    cls = Slave if version == 2 else Slave3
    s = cls(dirs[version], identifier, strings=strings, params=params, initialize=False)
    if ints:
        set_int = s.fmu.setInteger if version == 2 else s.fmu.setInt32
        set_int([s.vr[n] for n in ints], list(ints.values()))
    if initialize:
        s.fmu.exitInitializationMode()
    return s


def boolean(s, name):
    return bool(s.fmu.getBoolean([s.vr[name]])[0])


def step_refused(s, t, h):
    """doStep(t, h) answered Discard (FMI 2.0: fmpy raises; FMI 3.0: fmi3Discard)."""
    if isinstance(s, Slave3):
        status, terminate, _ = s.do_step(t, h)
        return status == DISCARD and terminate
    try:
        s.step(t, h)
    except Exception:
        return True
    return False


def get_state(s):
    return s.fmu.getFMUState() if isinstance(s, Slave3) else s.fmu.getFMUstate()


def set_state(s, state):
    (s.fmu.setFMUState if isinstance(s, Slave3) else s.fmu.setFMUstate)(state)


def replay(s, rest):
    """(rest(), rest() again after restoring the FMU state saved before the first): both runs' results."""
    state = get_state(s)
    first = rest()
    set_state(s, state)
    return first, rest()
