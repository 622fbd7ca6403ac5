"""The synthetic lab's invariants: the ground truth every later stage is tested against must be right."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.io.c3d import read_c3d
from pipeline.synth.anthropometry import Body
from pipeline.synth.conditions import CONDITIONS
from pipeline.synth.kinetics import G
from pipeline.synth.lab import simulate_pass

BODY = Body()


@pytest.fixture(scope="module", params=["robot-like", "normal"])
def sim(request):
    cond = CONDITIONS[request.param]
    return cond, [simulate_pass(cond, BODY, seed=s, direction=(1 if s % 2 else -1)) for s in (11, 12, 13)]


def test_segment_lengths_constant(sim):
    _, passes = sim
    for p in passes:
        jc = p.joint_centres
        for s in "LR":
            thigh = np.linalg.norm(jc[s + "HJC"] - jc[s + "KJC"], axis=1)
            shank = np.linalg.norm(jc[s + "KJC"] - jc[s + "AJC"], axis=1)
            assert np.ptp(thigh) < 1e-4 and abs(thigh.mean() - BODY.thigh) < 1e-4
            assert np.ptp(shank) < 1e-4 and abs(shank.mean() - BODY.shank) < 1e-4
        names = p.trial.marker_names
        for a, b in (("LHEE", "LTOE"), ("RHEE", "RTOE"), ("LASI", "RPSI"), ("C7", "STRN")):
            d = np.linalg.norm(p.clean_markers[:, names.index(a)] - p.clean_markers[:, names.index(b)], axis=1)
            assert np.ptp(d) < 1e-4, (a, b)


def test_stance_foot_never_slips(sim):
    cond, passes = sim
    fl = BODY.foot_points_local()
    for p in passes:
        t, sched = p.t_analog, p.schedule
        for i, side in enumerate(sched.side):
            s, f = sched.strike[i], sched.off[i]
            if not (np.isfinite(f) and t[0] <= s and f <= t[-1]):
                continue
            tau = (t - s) / (f - s)
            foot = p.track.feet[side]
            for lo, hi, point in ((0, cond.flat_foot_at, "HEEL"), (0, cond.heel_rise_at, "HEEL"),
                                  (cond.flat_foot_at, 1.0, "BALL")):
                m = (tau >= lo) & (tau <= hi)
                x = foot.point(fl[point])[m]
                assert np.max(np.linalg.norm(x - x[0], axis=1)) <= 1e-3, (side, i, point)
                assert np.all(np.abs(x[:, 2]) < 1e-9)  # on the floor


def test_ground_reaction_is_m_g_plus_a(sim, tmp_path):
    """Plates read back from the C3D sum to m (g + a_CoM) of the published CoM wherever all load is on plates."""
    from pipeline.io.c3d import write_c3d

    _, passes = sim
    for k, p in enumerate(passes):
        f = tmp_path / f"p{k}.c3d"
        write_c3d(p.trial, f)
        t = read_c3d(f)
        total = sum(pl.force for pl in t.plates)[::10]
        com = p.joint_centres["COM"]
        acc = np.gradient(np.gradient(com, 0.01, axis=0), 0.01, axis=0)
        expected = BODY.mass * (acc + [0, 0, G])
        a, b = p.window
        whole = np.ones(b - a, bool)  # every loaded foot has its CoP on a plate: the plates see the whole load
        for side in ("left", "right"):
            loaded = np.linalg.norm(p.loads.force[side][a:b], axis=1) > 1.0
            cop = np.nan_to_num(p.loads.cop[side][a:b]) @ p.to_lab.T + p.offset
            on_plate = (np.abs(cop[:, 0]) <= 0.6) & (np.abs(cop[:, 1]) <= 0.6)
            whole &= ~loaded | on_plate
        whole = whole[::10]
        whole[:3] = whole[-3:] = False  # one-sided differences at the ends
        err = np.linalg.norm(total[whole] - expected[whole], axis=1) / (BODY.mass * G)
        assert whole.sum() > 50
        assert np.percentile(err, 99) < 0.01 and err.max() < 0.02


def test_cop_region_times_match_table_5_4(sim, tmp_path):
    from pipeline.io.c3d import write_c3d

    cond, passes = sim
    fractions = []
    for k, p in enumerate(passes):
        f = tmp_path / f"p{k}.c3d"
        write_c3d(p.trial, f)
        t = read_c3d(f, cop_threshold_n=5.0)  # the thesis' dwell times cover the whole stance, to the last newton
        at = t.analog_times
        for st in p.truth["stances"]:
            heel = np.array(st["heel_lab_m"])
            plate = next(pl for pl in t.plates if pl.corners[:, 0].min() <= heel[0] <= pl.corners[:, 0].max())
            m = (at >= st["foot_strike_s"]) & (at <= st["foot_off_s"])
            cop = plate.cop[m]
            if np.isnan(cop[:, 0]).mean() > 0.05 or not (-0.6 < heel[1] < 0.6 - BODY.foot_length):
                continue  # the stance is not wholly on the plate
            axis = (p.to_lab @ np.array([np.cos(st["yaw_rad"]), np.sin(st["yaw_rad"]), 0.0]))
            u = ((cop - heel) @ axis) / BODY.foot_length
            u = u[np.isfinite(u)]
            fractions.append([np.mean(u < 1 / 3), np.mean((u >= 1 / 3) & (u < 2 / 3)), np.mean(u >= 2 / 3)])
    assert len(fractions) >= 2
    got = 100 * np.mean(fractions, axis=0)
    assert np.all(np.abs(got - 100 * np.array(cond.cop_dwell)) <= 2.0), got
