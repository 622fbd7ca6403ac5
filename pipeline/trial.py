"""The one data model carried through the gait stages: a :class:`Trial`.

A trial is what a reader makes of one lab file: markers, force plates and labelled events, in SI units, with
a log of every conversion applied, so that nothing is altered silently.

Frames: a freshly read trial is in the *lab* frame of its file (``trial.frame == "lab"``); preprocessing
(:mod:`pipeline.gait.preprocess`) rotates it into the *progression* frame (x forward, y left, z up, origin on
the floor; DESIGN §3) and sets ``trial.frame = "progression"``.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

SIDES = ("left", "right")
EVENT_KINDS = ("foot_strike", "foot_off")


@dataclass(frozen=True, order=True)
class Event:
    """A gait event at capture time ``time_s`` [s] (the base of C3D ``EVENT:TIMES``)."""

    time_s: float
    side: str
    kind: str

    def __post_init__(self):
        if self.side not in SIDES:
            raise ValueError(f"event side must be one of {SIDES}, got {self.side!r}")
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"event kind must be one of {EVENT_KINDS}, got {self.kind!r}")


@dataclass
class ForcePlate:
    """One force platform, sampled at the trial's analog rate.

    Attributes
    ----------
    force
        ``[N, 3]`` ground reaction force acting *on the subject* [N], trial frame (vertical component
        positive when loaded).
    moment
        ``[N, 3]`` moment of that force about the plate's surface centre ``centre`` [N·m], trial frame.
    cop
        ``[N, 3]`` centre of pressure on the plate surface [m], trial frame; NaN where the vertical force is
        below the reader's threshold (default 20 N), where a CoP means nothing.
    corners
        ``[4, 3]`` plate corners [m], trial frame, in the file's order.
    origin
        ``[3]`` the FORCE_PLATFORM:ORIGIN vector as the file gives it, in the plate's own frame [m].
    type
        The C3D plate type (1-4), or 0 for plates read from a Nexus CSV export (already processed).
    """

    force: np.ndarray
    moment: np.ndarray
    cop: np.ndarray
    corners: np.ndarray
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    type: int = 0
    name: str = ""

    @property
    def centre(self) -> np.ndarray:
        """Geometric centre of the plate surface [m] (mean of the corners)."""
        return self.corners.mean(axis=0)

    @property
    def normal(self) -> np.ndarray:
        """Unit normal of the plate surface, oriented to the side the reaction force points to."""
        c = self.corners
        n = np.cross(c[1] - c[0], c[3] - c[0])
        n = n / np.linalg.norm(n)
        loaded = np.linalg.norm(self.force, axis=1) > 0.5 * np.nanmax(np.linalg.norm(self.force, axis=1)) \
            if len(self.force) and np.nanmax(np.abs(self.force)) > 0 else np.zeros(len(self.force), bool)
        if loaded.any() and np.nanmedian(self.force[loaded] @ n) < 0:
            n = -n
        return n


@dataclass
class Trial:
    """One walking trial in SI units.

    Attributes
    ----------
    markers
        ``[T, M, 3]`` marker positions [m]; NaN marks a gap.
    marker_names
        ``M`` labels with any ``Subject:`` prefix removed; duplicates made unique with ``~2``, ``~3`` suffixes.
    point_rate
        Marker sampling rate [Hz].
    start_time_s
        Capture time of sample 0 [s]: ``(first_frame - 1) / point_rate`` for a C3D whose first frame is
        ``first_frame`` (1-based), so that labelled event times index the arrays directly.
    analog_rate
        Force-plate sampling rate [Hz] (0 when there are no plates).
    plates
        The force plates that the file wires up.
    events
        Labelled gait events found in the file, sorted by time.
    subject, condition
        Identity from the manifest ("" when read ad hoc).
    subject_height_m, subject_mass_kg
        Anthropometry [m], [kg] from the manifest or command line (NaN when unknown).
    source, sha256
        The file this trial was read from and its checksum.
    frame
        ``"lab"`` as read, ``"progression"`` after :func:`pipeline.gait.preprocess.to_progression_frame`.
    log
        Every conversion applied since reading, one human-readable line each.
    meta
        Extra per-trial facts readers or preprocessing record (JSON-serialisable values only).
    """

    markers: np.ndarray
    marker_names: list[str]
    point_rate: float
    start_time_s: float = 0.0
    analog_rate: float = 0.0
    plates: list[ForcePlate] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    subject: str = ""
    condition: str = ""
    subject_height_m: float = float("nan")
    subject_mass_kg: float = float("nan")
    source: str = ""
    sha256: str = ""
    frame: str = "lab"
    log: list[str] = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.markers = np.asarray(self.markers, dtype=float)
        if self.markers.ndim != 3 or self.markers.shape[2] != 3:
            raise ValueError(f"markers must be [T, M, 3], got {self.markers.shape}")
        if self.markers.shape[1] != len(self.marker_names):
            raise ValueError("one marker name per marker column is required")
        self.events = sorted(self.events)

    # -- sizes and time ---------------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return self.markers.shape[0]

    @property
    def times(self) -> np.ndarray:
        """Capture time of each marker sample [s]."""
        return self.start_time_s + np.arange(self.n_frames) / self.point_rate

    @property
    def n_analog(self) -> int:
        return self.plates[0].force.shape[0] if self.plates else 0

    @property
    def analog_times(self) -> np.ndarray:
        """Capture time of each analog sample [s] (analog sample 0 coincides with marker sample 0)."""
        return self.start_time_s + np.arange(self.n_analog) / self.analog_rate if self.plates else np.zeros(0)

    @property
    def duration_s(self) -> float:
        return self.n_frames / self.point_rate

    # -- access -----------------------------------------------------------------------------------------
    def index(self, name: str) -> int:
        """Column of marker ``name`` (exact label after prefix removal); KeyError if absent."""
        try:
            return self.marker_names.index(name)
        except ValueError:
            raise KeyError(name) from None

    def marker(self, name: str) -> np.ndarray:
        """``[T, 3]`` trajectory of marker ``name`` [m]."""
        return self.markers[:, self.index(name), :]

    def copy(self) -> "Trial":
        return copy.deepcopy(self)

    def note(self, line: str) -> None:
        """Record one conversion in the trial's log."""
        self.log.append(line)
