"""The ``events/1`` artifact of one trial (``processed/events/<trial>.json``): the detections of one
registered detector, what it used, the file's labelled events and the accuracy of the first against the second.

Keys, in order: ``schema, trial, method, source, point_rate_hz, start_time_s, n_frames, frame_definition,
settings, landmark_fallbacks, kinematic (profile, detector, settings; the detectors that make the marker-only
choice), plates (every contact, with its status; the detectors that read the plates, on a trial with plates),
events, labelled, accuracy`` (None without labelled events).
"""
from __future__ import annotations

import logging

from pipeline.errors import InputError
from pipeline.gait.events.accuracy import accuracy
from pipeline.gait.events.base import DEFAULT_THRESHOLD_N, Detection, _require_progression, _round, frame_of
from pipeline.gait.events.markers import landmark_notes
from pipeline.gait.events.registry import DETECTORS, METHODS, run
from pipeline.trial import Trial

log = logging.getLogger(__name__)
SCHEMA = "events/1"


FRAME_NOTE = ("frame: 0-based index into the trial arrays of the marker sample nearest to time_s, "
              "round((time_s - start_time_s) * point_rate_hz); time_s: capture time [s], the base of C3D "
              "EVENT:TIMES, interpolated between samples")


def _check_sides(trial: Trial, method: str, detections: list[Detection]) -> None:
    sides = {d.side for d in detections}
    if not detections:
        raise InputError(trial.source or None, f"no gait events found by method {method!r}")
    if len(sides) == 1:
        side = sides.pop()
        other = "right" if side == "left" else "left"
        raise InputError(trial.source or None,
                         f"method {method!r} found events for the {side} foot only ({len(detections)} events, none "
                         f"for the {other}); check the {other} foot's markers, or the plates")


def events_document(trial: Trial, method: str = "auto", *, threshold_n: float = DEFAULT_THRESHOLD_N,
                    trial_id: str | None = None) -> dict:
    """The ``events/1`` artifact of one trial: detections by ``method``, the file's labelled events, and the
    :func:`accuracy` of the first against the second (None without labels).

    Raises
    ------
    InputError
        No events, or events on one side only; ``plates`` on a trial without plates.
    MissingLandmarkError
        No usable foot marker (kinematic methods and plate assignment).
    """
    if method not in DETECTORS:
        raise ValueError(f"unknown event detector {method!r}; known: {', '.join(METHODS)}")
    _require_progression(trial)
    notes = landmark_notes(trial)
    found = run(trial, method, threshold_n=threshold_n)
    detections = found.detections
    _check_sides(trial, method, detections)
    extra: dict = {}
    if found.kinematic is not None:
        extra["kinematic"] = found.kinematic
    if found.contacts is not None:
        extra["plates"] = [c.as_dict() for c in found.contacts]
        for c in found.contacts:
            if c.status != "ok":
                log.info("%s: %s contact %s-%s s ignored (%s): %s", trial.source or "trial", c.name,
                         _round(c.on_s, 3), _round(c.off_s, 3), c.status, c.how)
    labelled = [{"side": e.side, "kind": e.kind, "time_s": round(float(e.time_s), 6),
                 "frame": frame_of(trial, e.time_s)} for e in trial.events]
    return {
        "schema": SCHEMA,
        "trial": trial_id or trial.meta.get("trial_id") or "",
        "method": method,
        "source": trial.source,
        "point_rate_hz": trial.point_rate,
        "start_time_s": trial.start_time_s,
        "n_frames": trial.n_frames,
        "frame_definition": FRAME_NOTE,
        "settings": found.settings,
        "landmark_fallbacks": notes,
        **extra,
        "events": [d.as_dict() for d in detections],
        "labelled": labelled,
        "accuracy": accuracy(trial.events, detections) if trial.events else None,
    }
