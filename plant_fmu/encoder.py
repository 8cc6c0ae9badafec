"""The Encoder FMUs: joint angles quantised to whole counts, rates exact or estimated from them,
delayed by whole samples; `Encoder` for 2 joints, `Encoder3` for 3, `Encoder6` and `Encoder7` for the
spatial arms.

The model is plant_fmu.devices' (docs/models.md, "Encoder and actuator"); this module keeps
its state: the delay line, the last sample's quantised angles and the low-pass's outputs.
"""

import operator

from fmu_runtime.fmu_base import Bound, DefaultExperiment, FmuSlave, attribute_setter

from . import devices


def channels(n):
    """(inputs, outputs) of an n-joint encoder: (name, unit, what) each, angles then rates."""
    inputs = (tuple(("theta%d" % i, "rad", "angle of joint %d" % i) for i in range(1, n + 1))
              + tuple(("omega%d" % i, "rad/s", "rate of joint %d" % i) for i in range(1, n + 1)))
    return inputs, tuple((name + "_meas", unit, what) for name, unit, what in inputs)


class EncoderSlave(FmuSlave):
    """Base of the encoder FMUs: N joints; a subclass sets N."""

    N = 0
    STATE = ("line", "previous", "filtered", "dt")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=1e-4)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare("counts", "parameter", 0, None,
                     "counts per revolution; an angle reads q floor(theta / q), q = 2 pi / counts "
                     "(0 = exact angles)", minimum=0)
        self.declare("rate", "parameter", "exact", None,
                     "the measured rate: exact (the input passed through) or difference (backward "
                     "difference of the quantised angles over the encoder's step)",
                     choices=devices.RATE_MODES)
        self.declare("cutoff", "parameter", 0.0, "Hz",
                     "corner of the first-order low-pass on the difference estimate, at most half the "
                     "sampling rate 1 / (2 h_s) (0 = none)", minimum=0.0)
        self.declare("delay", "parameter", 0, None,
                     "delay of the outputs in whole samples (doSteps); before enough samples exist, "
                     "the first sample's values", minimum=0)
        inputs, outputs = channels(self.N)
        for name, unit, what in inputs:
            self.declare(name, "input", 0.0, unit, "true %s" % what)
        for (name, unit, what), (source, _, _) in zip(outputs, inputs):
            depends = (source, "counts") if unit == "rad" else (source, "rate")
            self.declare(name, "output", 0.0, unit, "measured %s" % what, depends=depends)
        self._read_angles = operator.attrgetter(*(name for name, _, _ in inputs[:self.N]))
        self._read_rates = operator.attrgetter(*(name for name, _, _ in inputs[self.N:]))
        self._store_outputs = attribute_setter(tuple(name for name, _, _ in outputs))
        self.line = self.previous = self.filtered = ()
        self.dt = None   # the time since the last sample, s; None before the first doStep
        self.parameters_changed()

    BOUNDS = {name: Bound(message=text) for name, text in devices.ENCODER_REFUSALS.items()}

    def rules(self):
        return devices.cutoff_refusal(self.cutoff, self.rate)

    def _sample(self, dt):
        """One sample of the inputs set now, the last sample dt [s] ago (None: none)."""
        alpha = 1.0 if dt is None else devices.lowpass_alpha(self.cutoff, dt)
        angles, rates = devices.encoder_sample(self._read_angles(self), self._read_rates(self), self.previous,
                                               self.filtered, dt, self.counts, self.rate, alpha)
        self.previous, self.filtered = angles, rates
        return angles + rates

    def refresh(self):
        """In initialization: the first sample, filling the delay line; the outputs are its values."""
        if not self._stepping:
            self.previous = self.filtered = (0.0,) * self.N
            self.dt = None
            self.line = devices.delay_line(self._sample(None), self.delay)
        self._store_outputs(self, self.line[0])
        return True

    def step(self, t, h):
        why = devices.nyquist_refusal(self.cutoff, h)
        if why is not None:
            return self.fail("doStep from t = %.9g s: %s" % (t, why))
        self.line, out = devices.delay_push(self.line, self._sample(self.dt))
        self.dt = h
        self._store_outputs(self, out)
        return True


class Encoder(EncoderSlave):
    """The 2-joint encoder."""

    N = 2
    description = ("Encoder of 2 joints: theta_meas = q floor(theta / q), q = 2 pi / counts (0: exact); "
                   "omega_meas exact or the backward difference of the quantised angles over the step, "
                   "low-passed (exact discretisation, corner cutoff); both delayed by `delay` samples. "
                   "Sampled-data: doStep(t, h) samples the inputs set for t and holds the result over "
                   "[t, t+h]; in initialization the outputs are the first sample's.")


class Encoder3(EncoderSlave):
    """The 3-joint encoder."""

    N = 3
    description = Encoder.description.replace("of 2 joints", "of 3 joints")


class Encoder6(EncoderSlave):
    """The 6-joint encoder of the spatial arms."""

    N = 6
    description = Encoder.description.replace("of 2 joints", "of 6 joints")


class Encoder7(EncoderSlave):
    """The 7-joint encoder of the spatial arms (the Panda)."""

    N = 7
    description = Encoder.description.replace("of 2 joints", "of 7 joints")
