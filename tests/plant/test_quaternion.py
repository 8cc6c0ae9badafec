"""Tests of plant_fmu/quaternion.py against scipy.spatial.transform.Rotation (an independent
implementation) and against the algebra's identities."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from plant_fmu import quaternion as qt
from support import rotations


def as_xyzw(q):
    return [q[1], q[2], q[3], q[0]]


def random_unit(rng):
    q = rng.normal(size=4)
    return tuple(q / np.linalg.norm(q))


def test_product_rotation_and_matrix_agree_with_scipy():
    rng = np.random.default_rng(1)
    for _ in range(200):
        a, b = random_unit(rng), random_unit(rng)
        v = tuple(rng.normal(size=3))
        ra, rb = Rotation.from_quat(as_xyzw(a)), Rotation.from_quat(as_xyzw(b))
        np.testing.assert_allclose(qt.to_matrix(a), ra.as_matrix(), atol=1e-14)
        np.testing.assert_allclose(rotations.rotate(a, v), ra.apply(v), atol=1e-13)
        # the product composes the rotations: R(a b) = R(a) R(b)
        np.testing.assert_allclose(qt.to_matrix(qt.mul(a, b)), (ra * rb).as_matrix(), atol=1e-14)
        np.testing.assert_allclose(rotations.rotate(qt.conj(a), rotations.rotate(a, v)), v, atol=1e-13)
        m = rotations.from_matrix(qt.to_matrix(a))
        assert m[0] >= 0.0
        np.testing.assert_allclose(m, a if a[0] >= 0 else [-x for x in a], atol=1e-13)


def test_rpy_is_urdfs_fixed_axis_convention():
    rng = np.random.default_rng(2)
    for _ in range(100):
        roll, pitch, yaw = rng.uniform(-math.pi, math.pi, size=3)
        rz = qt.to_matrix(qt.from_axis_angle((0, 0, 1), yaw))
        ry = qt.to_matrix(qt.from_axis_angle((0, 1, 0), pitch))
        rx = qt.to_matrix(qt.from_axis_angle((1, 0, 0), roll))
        expected = np.array(rz) @ np.array(ry) @ np.array(rx)
        np.testing.assert_allclose(qt.to_matrix(qt.from_rpy(roll, pitch, yaw)), expected, atol=1e-14)
        # scipy's extrinsic "xyz" is the same fixed-axis sequence
        np.testing.assert_allclose(expected, Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix(),
                                   atol=1e-14)


def test_log_exp_are_inverse_and_match_scipy_rotvec():
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = random_unit(rng)
        r = qt.log(q)
        assert np.linalg.norm(r) <= math.pi + 1e-15
        expected = Rotation.from_quat(as_xyzw(q)).as_rotvec()
        np.testing.assert_allclose(r, expected, atol=1e-12)
        e = qt.exp(r)
        np.testing.assert_allclose(e, q if q[0] >= 0 else [-x for x in q], atol=1e-13)
        assert qt.log(tuple(-x for x in q)) == pytest.approx(r, abs=1e-13)
    # small angles: the series branch is continuous with the closed form
    for angle in (1e-12, 1e-9, 3e-8, 1e-6):
        v = (angle, -2 * angle, 0.5 * angle)
        np.testing.assert_allclose(qt.log(qt.exp(v)), v, rtol=1e-12, atol=0)
    assert qt.log(rotations.IDENTITY) == (0.0, 0.0, 0.0)


def test_slerp_takes_the_shorter_way():
    rng = np.random.default_rng(4)
    for _ in range(50):
        a, b = random_unit(rng), random_unit(rng)
        np.testing.assert_allclose(qt.slerp(a, b, 0.0), a, atol=1e-13)
        end = qt.slerp(a, b, 1.0)
        np.testing.assert_allclose(qt.to_matrix(end), qt.to_matrix(b), atol=1e-13)
        mid = qt.slerp(a, b, 0.5)
        # the midpoint is half the relative angle from a, which is at most pi
        half = np.linalg.norm(qt.log(qt.mul(qt.conj(a), mid)))
        total = np.linalg.norm(qt.log(qt.mul(qt.conj(a), b)))
        assert total <= math.pi + 1e-12
        assert half == pytest.approx(0.5 * total, abs=1e-12)


def test_vector_helpers():
    a, b = (1.0, 2.0, 3.0), (-4.0, 0.5, 2.0)
    np.testing.assert_allclose(qt.cross(a, b), np.cross(a, b))
    assert qt.dot(a, b) == pytest.approx(np.dot(a, b))
    assert qt.add(a, b) == (-3.0, 2.5, 5.0)
    assert qt.sub(a, b) == (5.0, 1.5, 1.0)
    assert qt.scale(2.0, a) == (2.0, 4.0, 6.0)
    assert qt.norm(a) == pytest.approx(math.sqrt(14.0))
    np.testing.assert_allclose(qt.normalize((2.0, 0.0, 0.0, 0.0)), rotations.IDENTITY)
