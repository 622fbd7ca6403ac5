"""The coordinate method of Zeni et al. (2008) (source ``"zeni"``).

Zeni JA, Richards JG, Higginson JS (2008). Two simple methods for determining gait events during treadmill and
overground walking using kinematic data. Gait & Posture 27(4):710-714.
"""
from __future__ import annotations

from pipeline.gait.events.base import Detection, _detection, _extrema, _require_progression
from pipeline.gait.events.markers import foot_markers
from pipeline.gait.preprocess import body_centre
from pipeline.trial import SIDES, Trial


def detect_zeni(trial: Trial, rel_prominence: float = 0.3, min_distance_s: float = 0.25) -> list[Detection]:
    """The coordinate method of Zeni et al. (2008); source ``"zeni"``.

    Along the progression axis x [m]: foot strike at each maximum of heel x minus pelvis x (the heel is farthest
    ahead of the body), foot off at each minimum of toe x minus pelvis x (the toe is farthest behind). The
    pelvis is the centre of the pelvis landmarks (the body centre for cluster-only marker sets,
    :func:`~pipeline.gait.preprocess.body_centre`); extrema are refined to sub-frame times by a parabola and
    must stand out by ``rel_prominence`` of the signal's range, ``min_distance_s`` [s] apart. Works on a
    treadmill unchanged (the pelvis stays put, the feet move back and forth relative to it).
    """
    _require_progression(trial)
    pelvis = body_centre(trial)[0][:, 0]
    out = []
    for side in SIDES:
        foot = foot_markers(trial, side)
        for kind, marker, maxima in (("foot_strike", foot.heel, True), ("foot_off", foot.toe, False)):
            for i in _extrema(marker[:, 0] - pelvis, trial.point_rate, maxima, rel_prominence, min_distance_s):
                out.append(_detection(trial, trial.start_time_s + i / trial.point_rate, side, kind, "zeni"))
    return sorted(out)

