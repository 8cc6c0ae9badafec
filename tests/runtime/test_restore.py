"""An FMU state restored into an instance with other parameters is the saved instance's, bit for bit.

For every FMU class (in-process, as pythonfmu instantiates it): instance A, with its default
parameters, stepped k steps and its state serialized; a fresh instance B with other parameters
(every Real parameter moved, every String choice changed where the rules allow) that takes A's
serialized state; both stepped on with the same inputs: every variable of B equals A's, bit for
bit. Whatever the FMU derives from its parameters (a model, a shape function, cached options)
must so be recomputed from the restored parameters, never kept from B's own.
"""

import importlib
import math
import struct

import pytest

from harness.core import build

STEPS = 4


def _classes():
    return {s.identifier: getattr(importlib.import_module(s.module), s.identifier) for s in build.SPECS}


def _names(slave, table, params):
    return [n for vr, n in table.items() if (vr in slave._parameter_vrs) == params]


def _other(value, name):
    """A parameter value not the default, inside the usual bounds."""
    if name.startswith("q") and len(name) == 2:     # a quaternion component: turned, not zero
        return value + 0.3
    return value * 1.25 if value else 0.01


def _instance(cls, other=False):
    slave = cls(instance_name="restore")
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    if other:
        strings = {n: vr for vr, n in slave._string_names.items()}
        for name, choices in slave._declared.choices.items():
            for choice in reversed(choices):
                if choice != getattr(slave, name) and choice != "table":
                    slave.set_string([strings[name]], [choice])
                    if slave.validate() is None:
                        break
                    slave.set_string([strings[name]], [getattr(type(slave)(instance_name="x"), name)])
        for vr in sorted(set(slave._real_names) & slave._parameter_vrs):
            name = slave._real_names[vr]
            before = getattr(slave, name)
            slave.set_real([vr], [_other(before, name)])
            if slave.validate() is not None:
                slave.set_real([vr], [before])
    # inputs away from the singular zero pose, the same for A and B
    for i, vr in enumerate(sorted(vr for vr in slave._real_names if vr not in slave._parameter_vrs
                                  and vr not in slave._readonly)):
        slave.set_real([vr], [0.05 * (i % 7) + 0.1])
    slave.exit_initialization_mode()
    assert slave._error is None, (cls.__name__, other, slave._error)
    return slave


def _values(slave):
    names = {**slave._real_names, **slave._bool_names, **slave._int_names, **slave._string_names}
    out = {}
    for name in names.values():
        value = getattr(slave, name)
        out[name] = struct.pack("d", value).hex() if isinstance(value, float) else value
    return out


def _step(slave, k0, n, h):
    for k in range(k0, k0 + n):
        assert slave.do_step(k * h, h) is True, (type(slave).__name__, slave._error)


@pytest.mark.parametrize("identifier", sorted(_classes()))
def test_a_restored_state_is_the_saved_instance_whatever_its_parameters(identifier):
    cls = _classes()[identifier]
    h = cls.default_experiment.step_size
    a = _instance(cls)
    _step(a, 0, STEPS, h)
    data = a._fmu_state_to_bytes(a._get_fmu_state())
    b = _instance(cls, other=True)
    _step(b, 0, 1, h)
    b._set_fmu_state(cls._fmu_state_from_bytes(data))
    assert [m.msg for m in b.log_queue if m.status.name == "error"] == []
    _step(a, STEPS, STEPS, h)
    _step(b, STEPS, STEPS, h)
    assert _values(b) == _values(a)


def test_the_other_parameters_differ():
    # else the test above would prove nothing of an FMU
    for identifier, cls in _classes().items():
        a, b = _values(_instance(cls)), _values(_instance(cls, other=True))
        params = _names(cls(instance_name="x"), {**cls(instance_name="x")._real_names}, True)
        assert any(a[n] != b[n] for n in params) or not params, identifier
