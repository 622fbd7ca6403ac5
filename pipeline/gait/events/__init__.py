"""Gait events: foot strike and foot off of each foot, from force plates or from markers alone.

Every detector is a function ``(trial, **settings) -> list[Detection]``; the registry (:mod:`.registry`,
:data:`DETECTORS`) holds each under its name as ``(trial, *, threshold_n, **settings) ->`` :class:`Detected`, its
detections and what it used (settings, the kinematic choice, the plate contacts judged); :func:`detect` runs one
by name. They expect a preprocessed trial (``trial.frame ==
"progression"``: x forward, y left, z up, filtered markers, see :mod:`pipeline.gait.preprocess`).

Time and frame
    ``Detection.time_s`` is *capture time* [s], the base of C3D ``EVENT:TIMES`` and of ``trial.events``
    (marker sample ``i`` is at ``trial.start_time_s + i / trial.point_rate``). Kinematic events are
    interpolated between marker samples and plate events between analog samples, so ``time_s`` is not
    rounded to a frame. ``Detection.frame`` is the 0-based index, into the trial's marker arrays, of the
    marker sample nearest to ``time_s`` (``round((time_s - start_time_s) * point_rate)``, clipped to the
    trial).

Detectors
    ``plates``
        The vertical plate force crossing a threshold (default 20 N) with hysteresis and a minimum contact
        time; each contact is given to the foot standing on the plate, or ignored (no foot; both feet) and
        reported (:func:`plate_contacts`).
    ``zeni``
        The coordinate method of Zeni et al. (2008): foot strike at the maxima of heel minus pelvis along the
        progression axis, foot off at the minima of toe minus pelvis.
    ``velocity``
        A foot-velocity method after Ghoussayni et al. (2004) and O'Connor et al. (2007): a foot is on the
        ground while its heel or its toe (or, ``points="sole"``, the slowest point of its sole) is slower than
        a threshold that scales with the walking speed; speeds are taken relative to the ground, on a treadmill
        the belt, whose speed is estimated. Foot strike is when the first of heel and toe comes to rest, foot
        off when the last one leaves, so a flat-foot (robot-like) landing, where heel and toe land together,
        is handled as well as a heel-toe one.
    ``kinematic``
        The marker-only choice for the gait seen in the trial: :func:`gait_profile` measures how the foot
        leaves the ground (peeling off about the toes, as human heel-toe gait does, or lifted as a whole, as
        in robot-like flat-foot gait and the synthetic lab's rigid foot) and :data:`KINEMATIC_SETTINGS` holds
        the velocity settings for each; Zeni is the fall-back when the walking speed cannot be told.
    ``auto``
        Plate events where a plate saw the contact, ``kinematic`` events elsewhere, each tagged with its
        ``source``.

Accuracy against labelled events is :func:`accuracy` (the matching rule of gaitkit, also that of the project's
external scorer); :func:`events_document` builds the ``events/1`` artifact (``processed/events/<trial>.json``):
``schema, trial, method, source, point_rate_hz, start_time_s, n_frames, frame_definition, settings,
landmark_fallbacks, kinematic (profile, detector, settings), plates (every contact, with its status), events,
labelled, accuracy`` (None without labelled events).

Modules
    ``base`` (:class:`Detection`, :class:`Detected`, time ↔ frame, signal helpers), ``markers`` (each foot's
    heel and toe, ground and walking speed, sole speed), ``plates``, ``zeni``, ``velocity``, ``kinematic``
    (:func:`gait_profile`, :data:`KINEMATIC_SETTINGS`), ``auto``, ``registry`` (:data:`DETECTORS`, :func:`detect`),
    ``accuracy``, ``document`` (:func:`events_document`). A new detector: one module, registered in ``registry``.

References
    Zeni JA, Richards JG, Higginson JS (2008). Two simple methods for determining gait events during
    treadmill and overground walking using kinematic data. Gait & Posture 27(4):710-714.
    O'Connor CM, Thorpe SK, O'Malley MJ, Vaughan CL (2007). Automatic detection of gait events using
    kinematic data. Gait & Posture 25(3):469-474.
    Ghoussayni S, Stevens C, Durham S, Ewins D (2004). Assessment and validation of a simple automated
    method for the detection of gait events and intervals. Gait & Posture 20(3):266-272.
"""
from __future__ import annotations

from pipeline.gait.events.accuracy import SPAN_MARGIN_S, TOLERANCES_S, accuracy
from pipeline.gait.events.auto import _alternating, detect_auto, run_auto  # noqa: F401 (_alternating: tests)
from pipeline.gait.events.base import DEFAULT_THRESHOLD_N, Detected, Detection, frame_of
from pipeline.gait.events.document import FRAME_NOTE, SCHEMA, events_document
from pipeline.gait.events.kinematic import (BRISK_HEEL_TRAVEL_S, KINEMATIC_SETTINGS, ROLL_OFF_FROM, ROLL_OFF_TO,
                                            detect_kinematic, gait_profile, kinematic_settings, run_kinematic)
from pipeline.gait.events.markers import (FootMarkers, belt_speed, foot_markers, landmark_notes, sole_speed,
                                          walking_speed)
from pipeline.gait.events.plates import PlateContact, contact_intervals, detect_plates, plate_contacts, run_plates
from pipeline.gait.events.registry import DETECTORS, METHODS, detect, run
from pipeline.gait.events.velocity import detect_velocity
from pipeline.gait.events.zeni import detect_zeni
from pipeline.trial import EVENT_KINDS, SIDES

__all__ = ["BRISK_HEEL_TRAVEL_S", "DEFAULT_THRESHOLD_N", "DETECTORS", "EVENT_KINDS", "FRAME_NOTE",
           "KINEMATIC_SETTINGS", "METHODS", "ROLL_OFF_FROM", "ROLL_OFF_TO", "SCHEMA", "SIDES", "SPAN_MARGIN_S",
           "TOLERANCES_S", "Detected", "Detection", "FootMarkers", "PlateContact", "accuracy", "belt_speed",
           "contact_intervals", "detect", "detect_auto", "detect_kinematic", "detect_plates", "detect_velocity",
           "detect_zeni", "events_document", "foot_markers", "frame_of", "gait_profile", "kinematic_settings",
           "landmark_notes", "plate_contacts", "run", "run_auto", "run_kinematic", "run_plates", "sole_speed",
           "walking_speed"]
