"""Moving-obstacle detection and tracking on synthetic lidar scans made here.

The scans are exact ray casts: a 360 deg ring of 720 beams (0.5 deg) from the sensor against
discs (the visible arc only, with occlusion) and line segments, with seeded Gaussian range
noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest

from fuzzydwa.errors import ConfigError
from fuzzydwa.perception.tracking import (
    Tracker,
    TrackerConfig,
    Tracks,
    detect_clusters,
    match_tracks,
    tracks_to_obstacles,
)
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

N_BEAMS = 720
INC = 2 * math.pi / N_BEAMS
DT = 0.1
SENSOR = np.zeros(2)
CFG = TrackerConfig(angle_increment_rad=INC, n_beams=N_BEAMS, full_turn=True)

Disc = tuple[tuple[float, float], float]
Segment = tuple[tuple[float, float], tuple[float, float]]


def ray_scan(sensor: np.ndarray, discs: Sequence[Disc] = (),
             segments: Sequence[Segment] = (), *,
             rng: np.random.Generator | None = None, noise: float = 0.01,
             max_range: float = 10.0, first_angle: float = -math.pi
             ) -> tuple[np.ndarray, np.ndarray]:
    """Hit points ``(M, 2)`` in beam order and their beam indices ``(M,)``."""
    ang = first_angle + np.arange(N_BEAMS) * INC
    d = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    best = np.full(N_BEAMS, np.inf)
    for c, r in discs:
        # |s + t d - c|^2 = r^2, nearest root t > 0
        oc = sensor - np.asarray(c, dtype=float)
        b = d @ oc
        disc = b * b - (oc @ oc - r * r)
        t = -b - np.sqrt(np.maximum(disc, 0.0))
        best = np.where((disc > 0) & (t > 0) & (t < best), t, best)
    for a, b_ in segments:
        a = np.asarray(a, dtype=float)
        e = np.asarray(b_, dtype=float) - a
        # s + t d = a + u e, solved for t and u in [0, 1]
        den = d[:, 0] * (-e[1]) - d[:, 1] * (-e[0])
        w = a - sensor
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[0] * (-e[1]) - w[1] * (-e[0])) / den
            u = (d[:, 0] * w[1] - d[:, 1] * w[0]) / den
        ok = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1) & (t < best)
        best = np.where(ok, t, best)
    idx = np.flatnonzero(best < max_range)
    rng_m = best[idx]
    if rng is not None:
        rng_m = rng_m + rng.normal(0.0, noise, len(idx))
    return sensor + d[idx] * rng_m[:, None], idx


def run(motions, *, seconds: float, cfg: TrackerConfig = CFG, seed: int = 0, radius=0.3,
        hidden=lambda k, i: False, grid=None, tracker: Tracker | None = None):
    """Track discs whose centre and velocity at ``t`` are ``motion(t)``; every cycle's output."""
    rng = np.random.default_rng(seed)
    tracker = tracker or Tracker(cfg, DT)
    outs: list[tuple[float, Tracks, list]] = []
    for k in range(int(round(seconds / DT)) + 1):
        t = k * DT
        truth = [m(t) for m in motions]
        discs = [(tuple(p), radius) for i, (p, _) in enumerate(truth) if not hidden(k, i)]
        pts, beams = ray_scan(SENSOR, discs, rng=rng)
        outs.append((t, tracker.update(t, pts, SENSOR, grid, beams), truth))
    return outs


def constant(p0, v):
    p0, v = np.asarray(p0, float), np.asarray(v, float)
    return lambda t: (p0 + v * t, v)


def circle(centre, radius, speed, phase=0.0):
    c = np.asarray(centre, float)
    w = speed / radius

    def motion(t):
        a = phase + w * t
        return (c + radius * np.array([math.cos(a), math.sin(a)]),
                speed * np.array([-math.sin(a), math.cos(a)]))

    return motion


def truth_state(truth) -> ObstacleState:
    k = len(truth)
    return ObstacleState(np.array([p for p, _ in truth]).reshape(-1, 2),
                         np.array([v for _, v in truth]).reshape(-1, 2), np.full(k, 0.3),
                         np.zeros(k, bool), np.arange(k, dtype=np.int64))


# -- detection ------------------------------------------------------------------------------

@pytest.mark.parametrize(("centre", "r"), [((3.0, 1.0), 0.3), ((1.2, -0.5), 0.2),
                                           ((-5.0, 2.0), 0.15)])
def test_circle_fit_of_a_noiseless_disc(centre, r):
    pts, beams = ray_scan(SENSOR, [(centre, r)])
    z, radius, partial = detect_clusters(pts, SENSOR, CFG, beam_index=beams)
    assert len(z) == 1
    err = float(np.hypot(*(z[0] - centre)))
    assert err < 0.02, f"centre off by {err:.4f} m with {len(pts)} points"
    assert abs(radius[0] - r) < 0.02, f"radius {radius[0]:.4f} for {r}"
    assert not partial[0]


def test_centroid_bias_is_removed():
    # the mean of the visible arc sits ~pi/4 r in front of the centre; the fit is not there
    pts, beams = ray_scan(SENSOR, [((4.0, 0.0), 0.3)])
    z, _, _ = detect_clusters(pts, SENSOR, CFG, beam_index=beams)
    assert abs(pts[:, 0].mean() - 4.0) > 0.2
    assert abs(z[0, 0] - 4.0) < 0.02


def test_disc_across_the_seam_of_a_full_turn_is_one_cluster():
    # beams start at -pi: a disc straight behind (bearing pi) is cut by the scan's seam
    pts, beams = ray_scan(SENSOR, [((-3.0, 0.0), 0.3)])
    assert beams[0] == 0 and beams[-1] == N_BEAMS - 1
    z, _, _ = detect_clusters(pts, SENSOR, CFG, beam_index=beams)
    assert len(z) == 1 and np.hypot(*(z[0] - (-3.0, 0.0))) < 0.03
    # the same points as a partial scan: two half discs
    open_scan = TrackerConfig(angle_increment_rad=INC)
    z2, _, _ = detect_clusters(pts, SENSOR, open_scan, beam_index=beams)
    assert len(z2) == 2
    # without beam indices the points are consecutive beams; all 720 are not there, so the
    # first and last are not neighbours
    z3, _, _ = detect_clusters(pts, SENSOR, CFG)
    assert len(z3) == 2


def test_missing_beams_split_clusters_beyond_max_beam_gap():
    pts, beams = ray_scan(SENSOR, [((3.0, 0.0), 0.3)])
    mid = len(pts) // 2
    one_gap = np.delete(np.arange(len(pts)), [mid])  # one missing return: bridged
    z, _, _ = detect_clusters(pts[one_gap], SENSOR, CFG, beam_index=beams[one_gap])
    assert len(z) == 1
    three = np.delete(np.arange(len(pts)), [mid - 1, mid, mid + 1])
    z, _, _ = detect_clusters(pts[three], SENSOR, CFG, beam_index=beams[three])
    assert len(z) == 2


def test_partly_hidden_and_cut_clusters_are_partial():
    # the far disc's left part is behind the near one (a smaller, shifted fit): partial
    near, far = ((2.0, 0.0), 0.3), ((4.0, 0.5), 0.3)
    pts, beams = ray_scan(SENSOR, [near, far])
    det = detect_clusters(pts, SENSOR, CFG, beam_index=beams)
    assert len(det.centres) == 2
    order = np.argsort(det.centres[:, 0])
    assert list(det.partial[order]) == [False, True]
    assert det.radii[order][1] < 0.25
    # a 90 deg scan (180 beams) that begins at bearing -0.05 rad cuts a disc at bearing 0
    fov = TrackerConfig(angle_increment_rad=INC, n_beams=180)
    pts, beams = ray_scan(SENSOR, [((3.0, 0.0), 0.3)], first_angle=-0.05)
    keep = beams < 180
    det = detect_clusters(pts[keep], SENSOR, fov, beam_index=beams[keep])
    assert len(det.centres) == 1 and det.partial[0]
    pts, beams = ray_scan(SENSOR, [((3.0, 0.0), 0.3)], first_angle=-math.pi / 4)
    keep = beams < 180  # -45 to 45 deg: the disc in the middle
    det = detect_clusters(pts[keep], SENSOR, fov, beam_index=beams[keep])
    assert len(det.centres) == 1 and not det.partial[0]


def test_partial_detections_start_no_track():
    tracker = Tracker(CFG, DT)
    near, far = ((2.0, 0.0), 0.3), ((4.0, 0.5), 0.3)
    pts, beams = ray_scan(SENSOR, [near, far])
    for k in range(6):
        out = tracker.update(k * DT, pts, SENSOR, beam_index=beams)
    assert len(out.detections) == 2 and len(out) == 1
    assert np.hypot(*(out.obstacles.position[0] - near[0])) < 0.03


def test_two_discs_side_by_side_are_two_clusters():
    pts, beams = ray_scan(SENSOR, [((3.0, 0.0), 0.3), ((3.0, 0.8), 0.3)])
    z, _, _ = detect_clusters(pts, SENSOR, CFG, beam_index=beams)
    assert len(z) == 2


# -- (a) constant velocity ------------------------------------------------------------------

def test_constant_velocity_disc_is_tracked():
    v = (0.6, -0.3)
    outs = run([constant((1.0, 2.0), v)], seconds=5.0)
    t, tracks, truth = outs[-1]
    assert len(tracks) == 1
    pos_err = float(np.hypot(*(tracks.obstacles.position[0] - truth[0][0])))
    vel_err = float(np.hypot(*(tracks.obstacles.velocity[0] - truth[0][1])))
    assert vel_err < 0.05, f"velocity error {vel_err:.4f} m/s at t={t:.1f}"
    assert pos_err < 0.05, f"position error {pos_err:.4f} m at t={t:.1f}"
    assert abs(tracks.obstacles.size[0] - 0.3) < 0.03
    assert not tracks.obstacles.is_square.any()
    assert tracks.ids.dtype == np.int64 and tracks.obstacles.index[0] == tracks.ids[0]
    assert tracks.covariance.shape == (1, 4, 4)
    cov = tracks.covariance[0]
    assert np.allclose(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) > 0)
    # one track for the whole run, confirmed at the third scan
    assert all(len(o.ids) == 0 for _, o, _ in outs[:2])
    assert all(list(o.ids) == [0] for _, o, _ in outs[2:])


# -- (b) turning ----------------------------------------------------------------------------

def test_turning_disc_velocity_error_is_bounded():
    outs = run([circle((3.0, 0.0), 2.0, 0.5)], seconds=12.0)
    errs = []
    for t, tracks, truth in outs:
        if t >= 2.0:
            assert len(tracks) == 1, f"lost the track at t={t:.1f}"
            errs.append(float(np.hypot(*(tracks.obstacles.velocity[0] - truth[0][1]))))
    worst = max(errs)
    assert worst < 0.15, f"velocity error up to {worst:.3f} m/s after 2 s (bound 0.15)"
    assert {int(o.ids[0]) for t, o, _ in outs if t >= 2.0} == {0}


# -- (c) crossing ---------------------------------------------------------------------------

def _ids_by_truth(outs, t_from):
    """For each true obstacle, the set of track ids matched to it (nearest within 0.5 m)."""
    seen: list[set[int]] = [set(), set()]
    for t, tracks, truth in outs:
        if t < t_from:
            continue
        for i, (p, _) in enumerate(truth):
            if len(tracks) == 0:
                continue
            d = np.hypot(*(tracks.obstacles.position - p).T)
            j = int(np.argmin(d))
            if d[j] < 0.5:
                seen[i].add(int(tracks.ids[j]))
    return seen


def test_crossing_in_bearing_with_occlusion_keeps_ids():
    # the near disc passes in front of the far one: the far one is hidden for a few scans
    a = constant((3.0, -2.0), (0.0, 0.8))
    b = constant((5.0, 2.5), (0.0, -0.8))
    outs = run([a, b], seconds=5.0)
    seen = _ids_by_truth(outs, 0.5)
    assert len(seen[0]) == 1 and len(seen[1]) == 1 and seen[0] != seen[1], seen
    t, tracks, truth = outs[-1]
    m = match_tracks(tracks.obstacles, truth_state(truth), 0.5)
    assert (m.missed, m.false) == (0, 0) and m.vel_rmse < 0.1, m


def test_passing_side_by_side_keeps_ids():
    # opposite velocities, 0.7 m apart at the closest (0.1 m between the surfaces)
    a = constant((4.0, -2.0), (0.0, 0.6))
    b = constant((4.7, 2.0), (0.0, -0.6))
    outs = run([a, b], seconds=6.0)
    seen = _ids_by_truth(outs, 0.5)
    assert len(seen[0]) == 1 and len(seen[1]) == 1 and seen[0] != seen[1], seen


def test_conflicting_gates_are_resolved_by_assignment():
    # two close discs moving together: both detections fall in both gates at birth
    outs = run([constant((3.0, 0.0), (0.0, 0.3)), constant((3.0, 0.65), (0.0, 0.3))],
               seconds=3.0, radius=0.2)
    t, tracks, truth = outs[-1]
    m = match_tracks(tracks.obstacles, truth_state(truth), 0.3)
    assert (m.missed, m.false) == (0, 0) and m.pos_rmse < 0.05, m


# -- (d) walls and the known map ------------------------------------------------------------

def test_wall_segment_gives_no_detection_and_no_track():
    wall = ((2.0, -1.5), (2.0, 1.5))
    tracker = Tracker(CFG, DT)
    rng = np.random.default_rng(1)
    for k in range(10):
        pts, beams = ray_scan(SENSOR, segments=[wall], rng=rng)
        assert len(pts) > 140  # about 74 deg of beams on the wall
        out = tracker.update(k * DT, pts, SENSOR, beam_index=beams)
        assert len(out.detections) == 0 and len(out) == 0
    assert len(tracker.live_ids) == 0


def test_points_on_the_known_map_are_dropped():
    res = 0.1
    occ = np.zeros((60, 80), dtype=bool)  # origin (-4, -3): x in [-4, 4], y in [-3, 3]
    occ[25:35, 70:75] = True  # a box x in [3.0, 3.5], y in [-0.5, 0.5]
    grid = OccupancyGrid(occ, res, (-4.0, -3.0))
    face = ((3.0, -0.5), (3.0, 0.5))
    pts, beams = ray_scan(SENSOR, [((1.5, 1.5), 0.3)], [face],
                          rng=np.random.default_rng(2))
    z, _, _ = detect_clusters(pts, SENSOR, CFG, beam_index=beams)
    assert len(z) == 2  # without the map the 1 m face is an obstacle-sized cluster
    z, _, _ = detect_clusters(pts, SENSOR, CFG, grid, beams)
    assert len(z) == 1 and np.hypot(*(z[0] - (1.5, 1.5))) < 0.05
    tracker = Tracker(CFG, DT)
    for k in range(10):
        out = tracker.update(k * DT, pts, SENSOR, grid, beams)
    assert len(out) == 1 and np.hypot(*(out.obstacles.position[0] - (1.5, 1.5))) < 0.05


def test_points_outside_the_known_map_count_as_static():
    grid = OccupancyGrid(np.zeros((20, 20), dtype=bool), 0.1, (-1.0, -1.0))
    pts, beams = ray_scan(SENSOR, [((3.0, 0.0), 0.3)])
    z, _, _ = detect_clusters(pts, SENSOR, CFG, grid, beams)
    assert len(z) == 0


# -- (e) coasting and death -----------------------------------------------------------------

def test_track_coasts_while_hidden_then_dies_after_max_coast():
    motion = constant((2.0, 1.0), (0.4, 0.2))
    # hidden for 5 scans (0.5 s), seen again, then gone for good from scan 40
    hidden = lambda k, i: 20 <= k < 25 or k >= 40  # noqa: E731
    outs = run([motion], seconds=6.0, hidden=hidden)
    for k in range(20, 25):
        t, tracks, truth = outs[k]
        assert len(tracks) == 1 and len(tracks.detections) == 0
        err = float(np.hypot(*(tracks.obstacles.position[0] - truth[0][0])))
        assert err < 0.1, f"coasting position off by {err:.3f} m at t={t:.1f}"
    assert all(list(o.ids) == [0] for _, o, _ in outs[2:40])  # the same track after the gap
    # gone at scan 40; last update at scan 39, coasting for max_coast_s = 1.0 s
    alive = [len(outs[k][1]) for k in range(40, 61)]
    assert alive[:10] == [1] * 10 and alive[11:] == [0] * 10, alive
    t, tracks, _ = outs[-1]
    assert len(tracks) == 0


# -- (f) births -----------------------------------------------------------------------------

def test_single_spurious_cluster_is_never_confirmed():
    tracker = Tracker(CFG, DT)
    pts, beams = ray_scan(SENSOR, [((2.0, -1.0), 0.2)])
    out = tracker.update(0.0, pts, SENSOR, beam_index=beams)
    assert len(out) == 0 and len(out.detections) == 1 and len(tracker.live_ids) == 1
    empty = np.zeros((0, 2))
    for k in range(1, 6):
        out = tracker.update(k * DT, empty, SENSOR)
        assert len(out) == 0
    assert len(tracker.live_ids) == 0  # dropped once it cannot make 3 hits in 5 scans


def test_confirmation_needs_n_hits_in_m_scans():
    pts, beams = ray_scan(SENSOR, [((2.0, -1.0), 0.2)])
    empty = np.zeros((0, 2))
    seen = [True, False, True, False, True]  # 3 of 5: confirmed on the fifth scan
    tracker = Tracker(CFG, DT)
    reported = [len(tracker.update(k * DT, pts if s else empty, SENSOR,
                                   beam_index=beams if s else None))
                for k, s in enumerate(seen)]
    assert reported == [0, 0, 0, 0, 1]
    seen = [True, False, False, True, False, True]  # the third hit after the 5-scan window
    tracker = Tracker(CFG, DT)
    reported = [len(tracker.update(k * DT, pts if s else empty, SENSOR,
                                   beam_index=beams if s else None))
                for k, s in enumerate(seen)]
    assert reported == [0] * 6
    assert list(tracker.live_ids) == [1]  # the first died at scan 4, a new one was born at 5
    cfg1 = TrackerConfig(angle_increment_rad=INC, confirm_hits=1, confirm_window=1)
    out = Tracker(cfg1, DT).update(0.0, pts, SENSOR, beam_index=beams)
    assert len(out) == 1 and np.all(out.obstacles.velocity == 0)


def test_standing_obstacle_off_the_map_is_reported_with_zero_velocity():
    outs = run([constant((2.5, 0.5), (0.0, 0.0))], seconds=2.0)
    _, tracks, _ = outs[-1]
    assert len(tracks) == 1
    assert np.all(tracks.obstacles.velocity == 0.0)


# -- lifecycle, determinism, input checks ---------------------------------------------------

def test_reset_and_determinism():
    motions = [constant((1.0, 2.0), (0.6, -0.3)), circle((-2.0, 0.0), 1.5, 0.4)]
    tracker = Tracker(CFG, DT)
    first = run(motions, seconds=2.0, tracker=tracker)
    tracker.reset()
    assert len(tracker.live_ids) == 0
    again = run(motions, seconds=2.0, tracker=tracker)
    for (_, a, _), (_, b, _) in zip(first, again, strict=True):
        assert np.array_equal(a.ids, b.ids)
        assert np.array_equal(a.obstacles.position, b.obstacles.position)
        assert np.array_equal(a.covariance, b.covariance)


def test_irregular_scan_times():
    tracker = Tracker(CFG, DT)
    motion = constant((1.0, 2.0), (0.6, -0.3))
    rng = np.random.default_rng(3)
    t = 0.0
    for _ in range(60):
        p, _ = motion(t)
        pts, beams = ray_scan(SENSOR, [(tuple(p), 0.3)], rng=rng)
        out = tracker.update(t, pts, SENSOR, beam_index=beams)
        t += float(rng.uniform(0.05, 0.15))
    assert len(out) == 1
    assert np.hypot(*(out.obstacles.velocity[0] - (0.6, -0.3))) < 0.05


def test_invariants_in_a_busy_scene_with_clutter():
    # 8 discs that may meet and hide each other, plus 3-point clutter clusters every scan
    rng = np.random.default_rng(7)
    ang = rng.uniform(-math.pi, math.pi, 8)
    p0 = np.stack([np.cos(ang), np.sin(ang)], axis=1) * rng.uniform(2.0, 6.0, (8, 1))
    vel = rng.uniform(-0.8, 0.8, (8, 2))
    tracker = Tracker(CFG, DT)
    for k in range(40):
        t = k * DT
        pts, beams = ray_scan(SENSOR, [(tuple(p), 0.25) for p in p0 + vel * t], rng=rng)
        c = rng.uniform(-6, 6, (2, 2))
        clutter = np.concatenate([c[0] + rng.normal(0, 0.02, (3, 2)),
                                  c[1] + rng.normal(0, 0.02, (3, 2))])
        out = tracker.update(t, np.concatenate([pts, clutter]), SENSOR)
        assert len(set(out.ids.tolist())) == len(out.ids)
        assert np.isfinite(out.obstacles.position).all()
        assert np.isfinite(out.obstacles.velocity).all()
        assert np.allclose(out.covariance, out.covariance.transpose(0, 2, 1))
        assert (np.linalg.eigvalsh(out.covariance) > 0).all()
        assert ((out.obstacles.size >= CFG.min_size_m - 1e-12)
                & (out.obstacles.size <= CFG.max_size_m + 1e-12)).all()
    assert 4 <= len(out) <= 12


def test_update_rejects_bad_input():
    tracker = Tracker(CFG, DT)
    tracker.update(1.0, np.zeros((0, 2)), SENSOR)
    with pytest.raises(ValueError, match="before the previous scan"):
        tracker.update(0.5, np.zeros((0, 2)), SENSOR)
    with pytest.raises(ValueError, match="finite"):
        tracker.update(math.nan, np.zeros((0, 2)), SENSOR)
    with pytest.raises(ValueError, match="shape"):
        tracker.update(2.0, np.zeros((4, 3)), SENSOR)
    with pytest.raises(ValueError, match="beam_index"):
        tracker.update(2.0, np.zeros((4, 2)), SENSOR, beam_index=np.arange(3))
    pts = np.array([[1.0, 0.0], [np.nan, 0.0], [1.0, 0.01], [1.0, 0.02]])
    assert len(tracker.update(2.0, pts, SENSOR).detections) == 1  # NaN rows ignored


# -- (g) configuration ----------------------------------------------------------------------

@pytest.mark.parametrize(("kwargs", "field"), [
    ({"break_m": -0.1}, "break_m"),
    ({"break_m": 0.0}, "break_m"),
    ({"gate_chi2": math.nan}, "gate_chi2"),
    ({"meas_std_m": math.inf}, "meas_std_m"),
    ({"accel_std_mps2": -1.0}, "accel_std_mps2"),
    ({"manoeuvre_accel_std_mps2": -1.0}, "manoeuvre_accel_std_mps2"),
    ({"manoeuvre_switch_prob": 1.0}, "manoeuvre_switch_prob"),
    ({"min_points": 0}, "min_points"),
    ({"min_points": 2.5}, "min_points"),
    ({"max_points": 2}, "max_points"),
    ({"min_size_m": 0.5, "max_size_m": 0.4}, "max_size_m"),
    ({"confirm_hits": 4, "confirm_window": 3}, "confirm_window"),
    ({"size_alpha": 1.5}, "size_alpha"),
    ({"max_coast_s": 0.0}, "max_coast_s"),
    ({"static_tol_cells": -1.0}, "static_tol_cells"),
    ({"break_m": "wide"}, "break_m"),
    ({"full_turn": 1}, "full_turn"),
    ({"full_turn": True}, "n_beams"),
    ({"full_turn": True, "n_beams": 360}, "angle_increment_rad"),
])
def test_bad_config_raises_one_line_config_error(kwargs, field):
    with pytest.raises(ConfigError) as info:
        TrackerConfig(**kwargs)
    assert info.value.field == field
    assert info.value.where == "tracker"
    assert "\n" not in str(info.value) and field in str(info.value)


@pytest.mark.parametrize("dt_hint", [0.0, -0.1, math.nan, 2.0])
def test_bad_dt_hint_raises(dt_hint):
    with pytest.raises(ConfigError) as info:
        Tracker(TrackerConfig(), dt_hint)
    assert "\n" not in str(info.value)
    assert info.value.field in ("dt_hint", "max_coast_s")


def test_default_config_is_valid():
    assert TrackerConfig().gate_chi2 == pytest.approx(9.21)
    assert CFG.full_turn


# -- (h) evaluation -------------------------------------------------------------------------

def test_match_tracks_scores():
    truth = ObstacleState(np.array([[0.0, 0.0], [2.0, 0.0], [5.0, 5.0]]),
                          np.array([[0.5, 0.0], [0.0, 0.5], [0.0, 0.0]]), np.full(3, 0.3),
                          np.zeros(3, bool), np.arange(3, dtype=np.int64))
    m = match_tracks(truth, truth, 0.5)
    assert m == (0.0, 0.0, 0, 0)
    pos_rmse, vel_rmse, missed, false = m  # a plain 4-tuple
    assert (pos_rmse, missed) == (0.0, 0)
    # two tracks near the first two obstacles (off by 0.1 m and 0.1 m/s), one far away
    tracks = tracks_to_obstacles(np.array([[0.1, 0.0, 0.5, 0.1], [2.0, 0.1, 0.1, 0.5],
                                           [9.0, 9.0, 0.0, 0.0]]), np.full(3, 0.3),
                                 np.array([7, 8, 9]))
    m = match_tracks(tracks, truth, 0.5)
    assert m.pos_rmse == pytest.approx(0.1) and m.vel_rmse == pytest.approx(0.1)
    assert (m.missed, m.false) == (1, 1)
    # the gate: nothing within 0.05 m
    m = match_tracks(tracks, truth, 0.05)
    assert math.isnan(m.pos_rmse) and (m.missed, m.false) == (3, 3)
    m = match_tracks(ObstacleState.empty(), truth, 0.5)
    assert math.isnan(m.vel_rmse) and (m.missed, m.false) == (3, 0)


def test_tracks_to_obstacles_zeroes_slow_velocities():
    obs = tracks_to_obstacles(np.array([[0.0, 0.0, 0.01, 0.0], [1.0, 1.0, 0.3, 0.0]]),
                              np.array([0.2, 0.3]), np.array([4, 5]), min_speed_mps=0.05)
    assert np.array_equal(obs.velocity, [[0.0, 0.0], [0.3, 0.0]])
    assert obs.index.dtype == np.int64 and list(obs.index) == [4, 5]


# -- (f) manoeuvres: the interacting multiple model filter ---------------------------------

def shuttle(p0, v, t_rev):
    """Straight at ``v`` until ``t_rev``, then back at ``-v`` (an instant reversal)."""
    p0, v = np.asarray(p0, float), np.asarray(v, float)

    def motion(t):
        if t <= t_rev:
            return p0 + v * t, v
        return p0 + v * t_rev - v * (t - t_rev), -v
    return motion


IMM = TrackerConfig(angle_increment_rad=INC, n_beams=N_BEAMS, full_turn=True,
                    manoeuvre_accel_std_mps2=4.0)


def _velocity_errors(outs, t_from, t_to):
    errs = []
    for t, tracks, truth in outs:
        if t_from <= t <= t_to and len(tracks):
            d = np.hypot(*(tracks.obstacles.position - truth[0][0]).T)
            j = int(np.argmin(d))
            errs.append(float(np.hypot(*(tracks.obstacles.velocity[j] - truth[0][1]))))
    return np.asarray(errs)


def test_imm_follows_a_reversal_sooner_than_one_model_and_is_as_quiet_between():
    m = shuttle((4.0, -1.5), (0.0, 0.6), t_rev=3.0)
    one = run([m], seconds=5.0, seed=3)
    imm = run([m], seconds=5.0, seed=3, cfg=IMM)
    # the first 0.4 s after the reversal (a 1.2 m/s change of velocity): the single model
    # reports the old velocity until its track is replaced; the IMM turns within two scans
    after_one = _velocity_errors(one, 3.15, 3.45)
    after_imm = _velocity_errors(imm, 3.15, 3.45)
    assert after_imm.mean() < 0.5 * after_one.mean() and after_imm[-1] < 0.15, \
        (after_imm, after_one)
    # cruising before it: the IMM's velocity noise no worse than 1.5x the single model's
    quiet_one = _velocity_errors(one, 1.5, 2.9)
    quiet_imm = _velocity_errors(imm, 1.5, 2.9)
    assert np.sqrt(np.mean(quiet_imm ** 2)) < max(1.5 * np.sqrt(np.mean(quiet_one ** 2)), 0.05)
    # one track throughout: the reversal does not break it (a predictor keeps its history)
    assert len({int(tr.ids[0]) for t, tr, _ in imm if t >= 1.0 and len(tr)}) == 1


def test_imm_mode_probability_rises_at_a_manoeuvre():
    tracker = Tracker(IMM, DT)
    run([shuttle((4.0, -1.5), (0.0, 0.6), t_rev=3.0)], seconds=2.9, cfg=IMM, tracker=tracker)
    cruising = float(tracker._mu[0, 1])
    run([shuttle((4.0, -1.5), (0.0, 0.6), t_rev=3.0)], seconds=3.3, cfg=IMM,
        tracker=(t2 := Tracker(IMM, DT)))
    assert cruising < 0.3 and float(t2._mu[0, 1]) > 0.5, (cruising, t2._mu)
    # the combined covariance holds the models' spread: symmetric and positive definite
    p = t2._p[0]
    assert np.allclose(p, p.T) and np.all(np.linalg.eigvalsh(p) > 0)


def test_imm_tracks_like_one_model_on_a_constant_velocity_disc():
    outs = run([constant((3.0, -2.0), (0.3, 0.5))], seconds=4.0, cfg=IMM)
    t, tracks, truth = outs[-1]
    m = match_tracks(tracks.obstacles, truth_state(truth), 0.5)
    assert (m.missed, m.false) == (0, 0) and m.vel_rmse < 0.1 and m.pos_rmse < 0.05, m
