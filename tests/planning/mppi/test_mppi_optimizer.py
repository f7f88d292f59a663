"""Nav2 MPPI's optimiser: the softmax update (a property test), the control sequence's
constraints and shift (optimizer_unit_tests.cpp), the period / model_dt handling, settings."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.mppi.models import Constraints, DiffDriveMotionModel, OmniMotionModel
from fuzzydwa.planning.mppi.optimizer import (
    MppiSettings,
    Optimizer,
    sample_controls,
    softmax_update,
)
from fuzzydwa.planning.mppi.utils import shift_columns_by_one_place

LOOSE = Constraints(100, -100, 100, 100, 1e6, -1e6, 1e6, -1e6, 1e6)


@pytest.mark.parametrize("seed", range(5))
def test_softmax_update_is_the_softmax_formula(seed):
    rng = np.random.default_rng(seed)
    b, t, temp = 7, 5, float(rng.uniform(0.1, 2.0))
    costs = rng.uniform(0, 50, b)
    controls = rng.normal(size=(b, t))
    w, seq = softmax_update(costs, controls, temp)
    e = np.exp(-costs / temp)
    expected_w = e / e.sum()
    assert np.allclose(w, expected_w)
    assert np.allclose(seq, [sum(expected_w[i] * controls[i, j] for i in range(b))
                             for j in range(t)])


def test_optimizer_update_adds_the_control_effort_then_weighs_the_samples():
    b, t = 6, 10  # fewer than 21 steps: no smoothing
    s = MppiSettings(batch_size=b, time_steps=t, model_dt=0.1, temperature=0.5, gamma=0.2)
    opt = Optimizer(s, LOOSE, DiffDriveMotionModel(LOOSE, 0.1), [], 0.1)
    rng = np.random.default_rng(3)
    opt.sequence[:, 0] = rng.normal(size=t)
    opt.sequence[:, 2] = rng.normal(size=t)
    u_v, u_w = opt.sequence[:, 0].copy(), opt.sequence[:, 2].copy()
    opt.cvx[:] = rng.normal(size=(b, t))
    opt.cwz[:] = rng.normal(size=(b, t))
    costs = rng.uniform(0, 3, b)
    opt._state = np.array([opt.cvx[:, 0].mean(), 0.0, opt.cwz[:, 0].mean()])
    effort = (s.gamma / s.vx_std ** 2 * ((opt.cvx - u_v) * u_v).sum(axis=1)
              + s.gamma / s.wz_std ** 2 * ((opt.cwz - u_w) * u_w).sum(axis=1))
    total = costs + effort
    w = np.exp(-(total - total.min()) / s.temperature)
    w /= w.sum()
    opt._update(costs.copy())
    assert np.allclose(opt.sequence[1:, 0], (w[:, None] * opt.cvx).sum(axis=0)[1:])
    assert np.allclose(opt.sequence[1:, 2], (w[:, None] * opt.cwz).sum(axis=0)[1:])
    assert opt.sequence[0, 0] == pytest.approx(opt._state[0])  # entry 0 is "now"


def test_sequence_constraints_hold_limits():
    c = Constraints(1.0, -1.0, 0.75, 2.0, 3.0, -3.0, 3.0, -3.0, 3.5)
    s = MppiSettings(batch_size=4, time_steps=50)
    opt = Optimizer(s, c, OmniMotionModel(c, s.model_dt), [], 0.05)
    for speed, value, expected in (((1.0, 0.75, 2.0), (1.0, 0.75, 2.0), (1.0, 0.75, 2.0)),
                                   ((1.0, 0.75, 2.0), (5.0, 5.0, 5.0), (1.0, 0.75, 2.0)),
                                   ((-1.0, -0.75, -2.0), (-5.0, -5.0, -5.0),
                                    (-1.0, -0.75, -2.0))):
        seq = np.tile(value, (50, 1)).astype(float)
        opt.apply_constraints(seq, speed=speed)
        assert np.allclose(seq, np.tile(expected, (50, 1)))


def test_sequence_constraints_limit_acceleration_from_the_speed():
    c = Constraints(1.0, -1.0, 0.0, 2.0, 1.0, -1.0, 1.0, -1.0, 1.0)
    s = MppiSettings(batch_size=4, time_steps=30, model_dt=0.05)
    opt = Optimizer(s, c, DiffDriveMotionModel(c, s.model_dt), [], 0.1)
    seq = np.ones((30, 3))
    opt.apply_constraints(seq, speed=(0.0, 0.0, 0.0))
    # entry 0 is now; each later step gains at most model_dt * ax_max
    assert np.allclose(seq[:5, 0], [0.0, 0.05, 0.1, 0.15, 0.2])


def test_shift_control_sequence():
    seq = np.zeros((100, 3))
    seq[0], seq[1], seq[2] = 9999, 6, 888
    shift_columns_by_one_place(seq.T, -1)
    assert seq[0].tolist() == [6, 6, 6]
    assert seq[1].tolist() == [888, 888, 888]
    assert seq[2].tolist() == [0, 0, 0]


def test_period_must_be_a_whole_multiple_of_model_dt():
    s = MppiSettings(batch_size=4, time_steps=30, model_dt=0.03)
    with pytest.raises(PlannerError, match="whole multiple"):
        Optimizer(s, LOOSE, DiffDriveMotionModel(LOOSE, 0.03), [], 0.1)
    assert Optimizer(MppiSettings(batch_size=4), LOOSE, DiffDriveMotionModel(LOOSE, 0.05), [],
                     0.1).shift_steps == 2


def test_a_cycle_is_reproducible_with_the_same_seed():
    c = Constraints(1.0, 0.0, 0.0, 1.0, 1.0, -1.0, 1.0, -1.0, 1.0)
    s = MppiSettings(batch_size=50, time_steps=30)
    opt = Optimizer(s, c, DiffDriveMotionModel(c, s.model_dt), [], 0.1)
    path = np.stack([np.linspace(0, 2, 41), np.zeros(41)], axis=1)
    cmd = opt.eval_control((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), path, np.zeros(41), 2.0, None)
    assert cmd is not None
    again = Optimizer(s, c, DiffDriveMotionModel(c, s.model_dt), [], 0.1)
    again.eval_control((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), path, np.zeros(41), 2.0, None)
    assert np.array_equal(opt.sequence, again.sequence)  # same seed, same cycle


@pytest.mark.parametrize("bad", [{"temperature": 0.0}, {"batch_size": 0}, {"model_dt": -1.0},
                                 {"sgf_order": 3}, {"vx_std": -0.1}, {"time_steps": 1}])
def test_settings_out_of_range_are_refused(bad):
    with pytest.raises(PlannerError):
        MppiSettings(**bad)


@pytest.mark.parametrize("axes", [2, 3])
def test_sample_controls_draws_numpys_variates_in_its_order(axes):
    # the compiled draw against rng.standard_normal(out=...) and the scaling written out, for
    # three cycles in a row (the generator's state moves on as NumPy's does)
    b, t = 40, 56
    seq = np.random.default_rng(1).normal(size=(t, 3))
    stds = np.array([0.2, 0.4, 0.3][:axes])
    cols = np.array([0, 2, 1][:axes], dtype=np.int64)
    mine, ref = np.random.default_rng(5), np.random.default_rng(5)
    noise, expected = np.empty((axes, b, t)), np.empty((axes, b, t))
    for _ in range(3):
        sample_controls(mine, noise, stds, np.ascontiguousarray(seq.T), cols)
        ref.standard_normal(out=expected)
        for a in range(axes):
            expected[a] = expected[a] * stds[a] + seq[:, cols[a]]
        assert np.array_equal(noise, expected)
    assert mine.standard_normal() == ref.standard_normal()
