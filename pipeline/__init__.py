"""Motion-capture-to-humanoid retargeting pipeline (after J. Rosado's thesis, Univ. Aveiro).

Notation used throughout the package:

- SI units inside: metres [m], seconds [s], newtons [N], newton-metres [N·m], radians [rad].
- Lab data, once preprocessed, lives in the *progression frame*: x along the walking direction, y to the
  left, z up, origin on the floor (DESIGN §3).
- Sides are ``"left"``/``"right"``; gait events are ``"foot_strike"``/``"foot_off"``.
- Times are *capture* times [s]: the time base of C3D ``EVENT:TIMES``, so that sample ``i`` of a trial is at
  ``trial.start_time_s + i / trial.point_rate``.

The package holds algorithms only; file-system policy (which folder, which artifact name) lives in ``stages``.
"""
from pipeline.errors import PipelineError, InputError, MissingLandmarkError
from pipeline.trial import Event, ForcePlate, Trial

__all__ = ["PipelineError", "InputError", "MissingLandmarkError", "Event", "ForcePlate", "Trial"]
