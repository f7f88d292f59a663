"""Nav2 MPPI's motion models: the expectations of nav2_mppi_controller/test/motion_model_tests.cpp
and the integration checks of optimizer_unit_tests.cpp (integrateStateVelocitiesTests)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.planning.mppi.models import (
    MOTION_MODELS,
    AckermannMotionModel,
    Constraints,
    DiffDriveMotionModel,
    OmniMotionModel,
    integrate,
)

ZERO = Constraints(0, 0, 0, 0, 0, 0, 0, 0, 0)  # Nav2's default-constructed constraints


def _state(b: int = 1000, t: int = 50):
    cvx = 10 * np.ones((b, t))
    cvy = 5 * np.ones((b, t))
    cwz = np.ones((b, t))
    vx, vy, wz = np.zeros((b, t)), np.zeros((b, t)), np.zeros((b, t))
    vx[:, 0] = 10
    wz[:, 0] = 1
    return cvx, cvy, cwz, vx, vy, wz


@pytest.mark.parametrize("cls", [DiffDriveMotionModel, AckermannMotionModel])
def test_non_holonomic_predict_follows_the_controls(cls):
    cvx, cvy, cwz, vx, vy, wz = _state()
    model = cls(ZERO, 0.0)
    model.predict(vx, wz, vy, cvx, cwz, cvy)
    assert np.allclose(vx, cvx)
    assert np.allclose(wz, cwz)
    assert np.allclose(vy, 0.0)  # non-holonomic: vy untouched
    assert model.holonomic is False


def test_omni_predict_follows_all_three_axes():
    cvx, cvy, cwz, vx, vy, wz = _state()
    vy[:, 0] = 5
    model = OmniMotionModel(ZERO, 0.0)
    model.predict(vx, wz, vy, cvx, cwz, cvy)
    assert np.allclose(vx, cvx) and np.allclose(vy, cvy) and np.allclose(wz, cwz)
    assert model.holonomic is True


@pytest.mark.parametrize("cls", [DiffDriveMotionModel, OmniMotionModel])
def test_diff_and_omni_apply_no_constraints(cls):
    i = np.arange(50, dtype=float)
    seq = np.stack([i ** 3, i ** 3, i ** 3], axis=1)
    before = seq.copy()
    cls(ZERO, 0.0).apply_constraints(seq)
    assert np.array_equal(seq, before)


@pytest.mark.parametrize("sign_v,sign_w", [(1, 1), (-1, 1), (-1, -1)])
def test_ackermann_constraint_keeps_the_minimum_turning_radius(sign_v, sign_w):
    i = np.arange(50, dtype=float)
    seq = np.stack([sign_v * i ** 3, np.zeros(50), sign_w * i ** 4], axis=1)
    before = seq.copy()
    model = AckermannMotionModel(ZERO, 0.0)
    assert model.min_turning_r == pytest.approx(0.2)  # Nav2's default
    model.apply_constraints(seq)
    assert np.array_equal(seq[:, 0], before[:, 0])  # vx unchanged
    assert not np.allclose(seq[:, 2], before[:, 2])  # wz reduced where it broke the radius
    assert np.all(np.sign(seq[1:, 2]) == sign_w)
    assert np.all(np.abs(seq[1:, 0]) / np.abs(seq[1:, 2]) >= 0.2 - 1e-12)


def test_ackermann_radius_must_be_positive():
    with pytest.raises(FuzzyDWAError, match="min_turning_r must be > 0"):
        AckermannMotionModel(ZERO, 0.05, 0.0)


def test_predict_limits_acceleration_per_step():
    # ClampRawControlsRewritesRawCommand's limits: one step of model_dt 1.0 at 1.0 per s^2
    c = Constraints(100, -100, 100, 100, 1, -1, 1, -1, 1)
    model = OmniMotionModel(c, 1.0)
    vx, vy, wz = np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3))
    cvx, cvy, cwz = 5 * np.ones((1, 3)), np.zeros((1, 3)), 5 * np.ones((1, 3))
    model.predict(vx, wz, vy, cvx, cwz, cvy)
    assert vx[0].tolist() == [0.0, 1.0, 2.0]
    assert wz[0].tolist() == [0.0, 1.0, 2.0]


def test_registry_holds_nav2s_three_models():
    assert set(MOTION_MODELS.names()) >= {"diff_drive", "omni", "ackermann"}


def test_integration_matches_nav2s_expectations():
    b, t, dt = 1000, 50, 0.1
    vx = 0.1 * np.ones((b, t))
    vx[:, 0] = 0.0
    vy = np.zeros((b, t))
    wz = np.zeros((b, t))
    x, y, yaw = integrate(vx, wz, vy, (0.0, 0.0, 0.0), dt)
    assert np.allclose(y, 0.0) and np.allclose(yaw, 0.0)
    assert np.allclose(x[1], np.arange(t) * 0.1 * dt, atol=1e-3)
    vy = 0.2 * np.ones((b, t))
    vy[:, 0] = 0.0
    x, y, yaw = integrate(vx, wz, vy, (0.0, 0.0, 0.0), dt)
    assert np.allclose(x[1], np.arange(t) * 0.1 * dt, atol=1e-3)
    assert np.allclose(y[1], np.arange(t) * 0.2 * dt, atol=1e-3)
    wz = 0.2 * np.ones((b, t))
    wz[:, 0] = 0.0
    x, y, _ = integrate(vx, wz, np.zeros((b, t)), (0.0, 0.0, 0.0), dt)
    ex = ey = 0.0
    for i in range(1, t):
        ex += 0.1 * math.cos(0.2 * dt * (i - 1)) * dt
        ey += 0.1 * math.sin(0.2 * dt * (i - 1)) * dt
        assert x[1, i] == pytest.approx(ex, abs=1e-6)
        assert y[1, i] == pytest.approx(ey, abs=1e-6)


@pytest.mark.parametrize("kind", ["diff_drive", "omni", "ackermann"])
def test_rollout_is_predict_then_integrate_bit_for_bit(kind):
    # the compiled pass the optimiser runs against the two reference calls, with controls
    # that cross both acceleration bounds and reverse (the mirrored bounds)
    rng = np.random.default_rng(7)
    b, t, dt = 300, 56, 0.05
    c = Constraints(0.5, -0.35, 0.5, 1.9, 3.0, -2.5, 3.0, -3.0, 3.5)
    model = MOTION_MODELS.get(kind)(c, dt)
    cvx = rng.normal(0.0, 0.6, (b, t))
    cwz = rng.normal(0.0, 1.5, (b, t))
    cvy = rng.normal(0.0, 0.5, (b, t)) if model.holonomic else None
    state = np.array([0.2, 0.1 if model.holonomic else 0.0, -0.3])
    pose = (1.5, -2.0, 2.9)
    vx, wz = np.empty((b, t)), np.empty((b, t))
    vy = np.empty((b, t)) if model.holonomic else None
    out = (np.empty((b, t)), np.empty((b, t)), np.empty((b, t)))
    x, y, yaw = model.rollout(state, cvx, cwz, cvy, vx, wz, vy, pose, out)
    rvx, rwz = np.empty((b, t)), np.empty((b, t))
    rvx[:, 0], rwz[:, 0] = state[0], state[2]
    rvy = None
    if model.holonomic:
        rvy = np.empty((b, t))
        rvy[:, 0] = state[1]
    model.predict(rvx, rwz, rvy, cvx, cwz, cvy)
    rx, ry, ryaw = integrate(rvx, rwz, rvy, pose, dt)
    assert np.array_equal(vx, rvx) and np.array_equal(wz, rwz)
    if model.holonomic:
        assert np.array_equal(vy, rvy)
    assert np.array_equal(x, rx) and np.array_equal(y, ry) and np.array_equal(yaw, ryaw)
    # the bounds were active: some speeds differ from their controls
    assert np.any(vx[:, 1:] != cvx[:, :-1]) and np.any(vx[:, 1:] == cvx[:, :-1])
