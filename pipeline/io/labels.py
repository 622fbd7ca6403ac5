"""Label hygiene shared by all readers: subject prefixes, duplicate names, gait-event labels.

Event labels come in many dialects: Vicon's ``Foot Strike`` / ``Foot Off`` with context ``Left``/``Right``,
``Left Foot Strike`` in one string, abbreviations such as ``RHS``, ``LTO``, ``RON``, ``LOFF``, ``LFS``, ``RIC``
(any case). :func:`parse_event_label` maps them to ``(side, kind)`` or ``None``.
"""
from __future__ import annotations

import re

_STRIKE = ("foot strike", "heel strike", "initial contact", "foot contact", "touch down", "touchdown",
           "foot on", "strike", "contact")
_OFF = ("foot off", "toe off", "terminal contact", "lift off", "liftoff", "foot lift")
_NOT_EVENTS = ("opposite", "heel rise", "heel off", "general", "event")
_ABBREV = re.compile(r"^(l|r|left|right)[ _.]?(hs|fs|ic|on|to|fo|off|tc)$")


def strip_prefix(label: str) -> str:
    """``'A22:RKNE'`` → ``'RKNE'``; whitespace trimmed."""
    label = label.strip()
    return label.rsplit(":", 1)[-1].strip() if ":" in label else label


def unique_names(labels: list[str]) -> tuple[list[str], list[str]]:
    """Make labels unique by suffixing repeats ``~2``, ``~3``…; returns the names and the log of renames."""
    seen: dict[str, int] = {}
    out, log = [], []
    for lab in labels:
        n = seen.get(lab, 0) + 1
        seen[lab] = n
        if n == 1:
            out.append(lab)
        else:
            out.append(f"{lab}~{n}")
            log.append(f"duplicate marker label {lab!r}: occurrence {n} renamed {lab}~{n}")
    return out, log


def parse_event_label(context: str, label: str) -> tuple[str, str] | None:
    """Map an event's context and label to ``(side, kind)``; ``None`` for events that are not gait events."""
    text = f"{context} {label}".lower().replace("_", " ").replace("-", " ")
    words = text.split()
    for w in words:
        m = _ABBREV.match(w)
        if m:
            side = "left" if m.group(1).startswith("l") else "right"
            kind = "foot_strike" if m.group(2) in ("hs", "fs", "ic", "on") else "foot_off"
            return side, kind
    side = "left" if "left" in words else "right" if "right" in words else None
    if side is None:
        return None
    rest = " ".join(w for w in words if w not in ("left", "right"))
    if any(p in rest for p in _NOT_EVENTS):  # "Heel Rise", "Opposite Foot Off": sub-events, not this foot's
        return None
    if any(p in rest for p in _OFF) or rest == "off":
        return side, "foot_off"
    if any(p in rest for p in _STRIKE):
        return side, "foot_strike"
    return None
