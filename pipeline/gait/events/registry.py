"""The registry of gait-event detectors: name → a function ``(trial, *, threshold_n, **settings) ->``
:class:`~pipeline.gait.events.base.Detected` (its detections and what it used). A new detector is one module
with such a function, registered here; :func:`detect` and the ``events/1`` document
(:func:`~pipeline.gait.events.document.events_document`) then know it, and the events stage offers it
(``--method``, from :data:`METHODS`). ``threshold_n`` [N] is the plate threshold, for the detectors that read the
plates; the others take it and leave it.
"""
from __future__ import annotations

from pipeline.gait.events.auto import run_auto
from pipeline.gait.events.base import DEFAULT_THRESHOLD_N, Detected, Detection
from pipeline.gait.events.kinematic import run_kinematic
from pipeline.gait.events.plates import run_plates
from pipeline.gait.events.velocity import detect_velocity
from pipeline.gait.events.zeni import detect_zeni
from pipeline.trial import Trial


def _markers_only(detector):
    """The registry's signature around a detector that reads no plate (``threshold_n`` left)."""
    def run(trial: Trial, *, threshold_n: float = DEFAULT_THRESHOLD_N, **settings) -> Detected:
        return Detected(detector(trial, **settings))
    run.__doc__ = f":func:`{detector.__name__}` as a registered detector: its detections, no setting recorded."
    return run


DETECTORS = {"plates": run_plates, "zeni": _markers_only(detect_zeni), "velocity": _markers_only(detect_velocity),
             "kinematic": run_kinematic, "auto": run_auto}
METHODS = tuple(DETECTORS)


def run(trial: Trial, method: str = "auto", **settings) -> Detected:
    """Run the detector registered as ``method`` in :data:`DETECTORS`; its detections sorted by time."""
    if method not in DETECTORS:
        raise ValueError(f"unknown event detector {method!r}; known: {', '.join(METHODS)}")
    out = DETECTORS[method](trial, **settings)
    out.detections = sorted(out.detections)
    return out


def detect(trial: Trial, method: str = "auto", **settings) -> list[Detection]:
    """Run the detector registered as ``method`` in :data:`DETECTORS`; events sorted by time."""
    return run(trial, method, **settings).detections
