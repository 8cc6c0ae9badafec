"""The SensorNoise FMU through FMI: documented stream, statistics, sampling, errors."""

import random

import numpy as np
import pytest

from support.fmu_slave import Slave

CH = ("theta1", "theta2", "omega1", "omega2")
MEAS = tuple(c + "_meas" for c in CH)
H = 1e-3


def _samples(fmu_dir, n, params, truth=lambda k: (0.3, -0.2, 1.0, 2.0)):
    """Measured minus true values: after initialization, then after each step."""
    s = Slave(fmu_dir, "SensorNoise", initialize=False)
    try:
        s.fmu.setInteger([s.vr["seed"]], [params.pop("seed", 0)])
        s.set(**params)
        s.set(**dict(zip(CH, truth(0))))
        s.fmu.exitInitializationMode()
        rows = [np.subtract(s.get(*MEAS), truth(0))]
        for k in range(n):
            s.set(**dict(zip(CH, truth(k))))
            s.step(k * H, H)
            rows.append(np.subtract(s.get(*MEAS), truth(k)))
        assert s.errors() == []
        return np.array(rows)
    finally:
        s.close()


STD = dict(std_theta1=1e-3, std_theta2=2e-3, std_omega1=0.05, std_omega2=0.1)


def test_draws_are_the_documented_stream(fmu_dir):
    got = _samples(fmu_dir, 50, dict(STD, seed=42))
    rng = random.Random(42)
    draws = [[rng.gauss() for _ in CH] for _ in range(50)]
    truth = np.array([0.3, -0.2, 1.0, 2.0])
    want = (truth + np.array(draws) * [STD["std_" + c] for c in CH]) - truth  # the FMU's own rounding
    # initialization and the first step use draw 0 (the measurement of the same sample), then one per step
    assert np.array_equal(got[0], want[0])
    assert np.array_equal(got[1:], want)


def test_statistics(fmu_dir):
    n = 20000
    got = _samples(fmu_dir, n, dict(STD, seed=7))[1:]
    std = np.array([STD["std_" + c] for c in CH])
    assert np.all(np.abs(got.mean(axis=0)) < 4 * std / np.sqrt(n))
    assert np.all(np.abs(got.std(axis=0) / std - 1) < 4 / np.sqrt(2 * n))
    assert np.all(np.abs(np.corrcoef(got.T) - np.eye(4)) < 4 / np.sqrt(n))


def test_zero_std_passes_through_exactly_and_channels_are_independent(fmu_dir):
    truth = lambda k: (0.1 * k, -0.2, 1.0 + k, 3.0)  # noqa: E731
    a = _samples(fmu_dir, 20, dict(std_theta1=0.0, std_theta2=1e-3, seed=3), truth)
    b = _samples(fmu_dir, 20, dict(std_theta1=5e-3, std_theta2=1e-3, seed=3), truth)
    assert (a[:, 0] == 0).all() and (a[:, 2:] == 0).all()
    assert np.array_equal(a[:, 1], b[:, 1])          # theta1's std leaves theta2's samples alone
    c = _samples(fmu_dir, 20, dict(std_theta1=0.0, std_theta2=1e-3, seed=4), truth)
    assert not np.array_equal(a[:, 1], c[:, 1])       # another seed, other samples


def test_sampled_data_semantics(fmu_dir):
    s = Slave(fmu_dir, "SensorNoise", params=dict(std_theta1=0.0))
    try:
        s.set(theta1=0.5)
        assert s.get("theta1_meas") == [0.0]  # setting inputs while stepping does not move the output ...
        s.step(0.0, H)
        assert s.get("theta1_meas") == [0.5]  # ... the next doStep publishes it
    finally:
        s.close()


def test_negative_std_is_refused_with_its_name(fmu_dir):
    s = Slave(fmu_dir, "SensorNoise", params=dict(std_omega1=-1.0), initialize=False)
    try:
        s.fmu.exitInitializationMode()
        with pytest.raises(Exception):
            s.step(0.0, H)
        assert any("std_omega1 = -1.0 must not be negative" in m for m in s.errors())
    finally:
        s.close()
