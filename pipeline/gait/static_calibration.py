"""Anatomical landmarks of a walk from its static calibration trial: each landmark the walk lacks is carried on
the segment cluster that it stands rigidly beside in the standing trial.

Cluster marker sets (OpenSim's, CAST, many clinical protocols) place the knee and ankle markers in a standing
trial only; the walk carries clusters of three or more markers per segment. For each canonical landmark
(:mod:`pipeline.io.landmarks`) found in the static trial and not in the walk:

1. the cluster: among the :data:`NEAREST` markers nearest the landmark in the standing pose that both trials
   see, the three whose distances to one another vary least over the walk (within :data:`RIGID_M`, the
   nearest such three; a landmark at a joint is carried by one segment's cluster, not a mix of two);
2. each walk frame: the rigid transform of that cluster from standing to walking (the rotation by
   :meth:`scipy.spatial.transform.Rotation.align_vectors` of the centred clusters, then the centroids), applied
   to the landmark's standing position.

The landmark is added to the walk under its static label; every reconstruction is one printed line.
"""
from __future__ import annotations

import itertools
import logging

import numpy as np

from pipeline.errors import InputError
from pipeline.io.landmarks import resolve
from pipeline.trial import Trial

log = logging.getLogger(__name__)
NEAREST = 6        # markers near a landmark tried as its cluster
RIGID_M = 0.005    # a cluster whose inter-marker distances vary less than this over the walk (SD) is rigid [m]


def standing_pose(static: Trial) -> np.ndarray:
    """``[M, 3]`` each marker's median position over the static trial [m] (NaN where never seen)."""
    with np.errstate(all="ignore"):
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmedian(static.markers, axis=0)


def add_static_landmarks(walk: Trial, static: Trial) -> Trial:
    """``walk`` with the canonical landmarks it lacks and ``static`` has, reconstructed on their clusters
    (module docstring); the walk unchanged where it lacks none. Raises InputError where the two trials share
    fewer than three markers near a landmark."""
    overrides = walk.meta.get("landmarks", {})
    have = resolve(walk.marker_names, overrides, np.isfinite(walk.markers).any(axis=(0, 2)))
    pose = standing_pose(static)
    in_static = resolve(static.marker_names, overrides, np.isfinite(pose).all(axis=1))
    missing = [c for c in in_static if c not in have]
    if not missing:
        return walk
    out = walk.copy()
    columns, names = [out.markers], list(out.marker_names)
    for canon in missing:
        label = static.marker_names[in_static[canon]]
        traj, cluster, rms = reconstruct(walk, static, pose, in_static[canon])
        columns.append(traj[:, None, :])
        names.append(label if label not in names else f"{label}~static")
        line = (f"{label} ({canon}) from the static trial, carried on {', '.join(cluster)} (rigid to "
                f"{1e3 * rms:.1f} mm RMS over the walk)")
        log.info("  %s: %s", walk.source and walk.source.rsplit("/", 1)[-1], line)
        out.note(f"static calibration: {line}")
    out.markers = np.concatenate(columns, axis=1)
    out.marker_names = names
    out.meta["static_trial"] = static.source
    return out


def reconstruct(walk: Trial, static: Trial, pose: np.ndarray, index: int):
    """The ``[T, 3]`` walk trajectory of static marker ``index``, the cluster's labels and its rigidity (RMS
    of the cluster's inter-marker distance changes over the walk [m])."""
    walk_index = {n: i for i, n in enumerate(walk.marker_names)}
    shared = [j for j, n in enumerate(static.marker_names)
              if j != index and n in walk_index and np.isfinite(pose[j]).all()
              and np.isfinite(walk.markers[:, walk_index[n]]).any()]
    if len(shared) < 3:
        raise InputError(walk.source or None, f"the static trial's {static.marker_names[index]} has fewer than "
                                              "three markers that the walk also carries: it cannot be placed")
    near = sorted(shared, key=lambda j: float(np.linalg.norm(pose[j] - pose[index])))[:NEAREST]
    best = min(itertools.combinations(near, 3), key=lambda c: _choice_key(walk, walk_index, static, pose, c, index))
    cols = [walk_index[static.marker_names[j]] for j in best]
    traj = _carry(walk.markers[:, cols, :], pose[list(best)], pose[index])
    return traj, [static.marker_names[j] for j in best], _rigidity(walk.markers[:, cols, :])


def _choice_key(walk, walk_index, static, pose, combo, index):
    """Rigid clusters first (SD below :data:`RIGID_M`), nearest first among them; else the most rigid."""
    sd = _rigidity(walk.markers[:, [walk_index[static.marker_names[j]] for j in combo], :])
    spread = np.linalg.norm(pose[list(combo)] - pose[list(combo)].mean(axis=0), axis=1).min()
    if spread < 0.01:   # three markers within a centimetre of their centre do not fix a rotation
        return (2, sd, 0.0)
    distance = float(sum(np.linalg.norm(pose[j] - pose[index]) for j in combo))
    return (0, distance, sd) if sd < RIGID_M else (1, sd, distance)


def _rigidity(cluster: np.ndarray) -> float:
    """RMS over the marker pairs of the SD of their distance over the frames that see all of them [m]."""
    seen = np.isfinite(cluster).all(axis=(1, 2))
    if seen.sum() < 2:
        return float("inf")
    c = cluster[seen]
    sds = [np.std(np.linalg.norm(c[:, a] - c[:, b], axis=1)) for a, b in itertools.combinations(range(c.shape[1]), 2)]
    return float(np.sqrt(np.mean(np.square(sds))))


def _carry(walk_cluster: np.ndarray, standing_cluster: np.ndarray, standing_point: np.ndarray) -> np.ndarray:
    """``[T, 3]``: ``standing_point`` moved by the rigid transform of ``standing_cluster`` ``[K, 3]`` onto
    each frame of ``walk_cluster`` ``[T, K, 3]`` (NaN where a cluster marker is not seen)."""
    from scipy.spatial.transform import Rotation

    out = np.full((len(walk_cluster), 3), np.nan)
    c0 = standing_cluster.mean(axis=0)
    a0 = standing_cluster - c0
    for k, frame in enumerate(walk_cluster):
        if not np.isfinite(frame).all():
            continue
        c1 = frame.mean(axis=0)
        rot, _ = Rotation.align_vectors(frame - c1, a0)
        out[k] = c1 + rot.apply(standing_point - c0)
    return out
