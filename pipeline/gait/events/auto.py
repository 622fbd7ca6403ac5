"""``auto``: plate events where a plate saw the contact, :mod:`kinematic <pipeline.gait.events.kinematic>`
events elsewhere, each tagged with its ``source``."""
from __future__ import annotations

import numpy as np

from pipeline.gait.events.base import DEFAULT_THRESHOLD_N, Detected, Detection
from pipeline.gait.events.kinematic import run_kinematic
from pipeline.gait.events.plates import PlateContact, _plate_events, plate_contacts
from pipeline.trial import SIDES, Trial


def detect_auto(trial: Trial, threshold_n: float = DEFAULT_THRESHOLD_N, window_s: float = 0.1,
                profile: dict | None = None, **plate_settings) -> list[Detection]:
    """Plate events where a plate saw the contact, :func:`detect_kinematic` events elsewhere.

    For every plate contact given to a foot (:func:`plate_contacts`, status ``"ok"``) whose strike the plate saw
    (``strike_seen``), that foot's kinematic strikes from ``window_s`` [s] before the plate's strike to
    ``window_s`` after its off are replaced by the plate's strike; likewise for the off. A contact already (or
    still) under way at the start (end) of the recording covers the time from the start (to the end). Each
    event keeps its ``source``: ``"plates"`` or the kinematic detector's name.
    """
    return run_auto(trial, threshold_n=threshold_n, window_s=window_s, profile=profile, **plate_settings).detections


def run_auto(trial: Trial, *, threshold_n: float = DEFAULT_THRESHOLD_N, window_s: float = 0.1,
             profile: dict | None = None, **plate_settings) -> Detected:
    """:func:`detect_auto`, with the kinematic choice (``kinematic``), every plate contact judged (``contacts``,
    None without plates) and the threshold (``settings``)."""
    kin = run_kinematic(trial, profile=profile)
    used = {"threshold_n": threshold_n}
    if not trial.plates:
        return Detected(kin.detections, used, kinematic=kin.kinematic)
    judged = plate_contacts(trial, threshold_n, **plate_settings)
    contacts = [c for c in judged if c.status == "ok"]
    plates = _plate_events(trial, contacts)
    found = _alternating(sorted([d for d in kin.detections if not _covered(d, contacts, window_s)] + plates))
    return Detected(found, used, kinematic=kin.kinematic, contacts=judged)


def _covered(d: Detection, contacts: list[PlateContact], window_s: float) -> bool:
    """Is the kinematic event ``d`` within ``window_s`` [s] of a contact whose plate saw that event?"""
    for c in contacts:
        lo = -np.inf if c.on_s is None else c.on_s - window_s
        hi = np.inf if c.off_s is None else c.off_s + window_s
        if c.side != d.side or not lo <= d.time_s <= hi:
            continue
        if d.kind == "foot_strike" and (c.on_s is None or c.strike_seen):
            return True
        if d.kind == "foot_off" and (c.off_s is None or c.off_seen):
            return True
    return False


def _alternating(events: list[Detection]) -> list[Detection]:
    """Per foot, strikes and offs alternate: where a plate event and a kinematic one of the same kind follow each
    other with no event of the other kind between (one stance's off seen twice: the plate's at 2.078 s, the
    foot velocity's at 2.202 s, beyond the ``window_s`` of :func:`detect_auto`), the plate's is kept."""
    drop: set[int] = set()
    for side in SIDES:
        last = None                      # index of the foot's last kept event
        for i in (i for i, d in enumerate(events) if d.side == side):
            prev = events[last] if last is not None else None
            if prev is not None and prev.kind == events[i].kind \
                    and (prev.source == "plates") != (events[i].source == "plates"):
                if events[i].source == "plates":
                    drop.add(last)
                else:
                    drop.add(i)
                    continue
            last = i
    return [d for i, d in enumerate(events) if i not in drop]
