"""Numbers as the gait tables show them: units' decimals, a true minus sign, "—" for a missing value."""
from __future__ import annotations

import math

MISSING = "—"


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


DECIMALS = {"m": 3, "s": 3, "m/s": 2, "steps/min": 1, "%": 1, "% cycle": 1, "deg": 1, "ms": 1}


def fmt(v, unit: str = "", decimals: int | None = None) -> str:
    if not _finite(v):
        return MISSING
    d = decimals if decimals is not None else DECIMALS.get(unit)
    if d is None:
        d = max(0, 2 - int(math.floor(math.log10(abs(v))))) if v else 0
    out = f"{v:.{d}f}"
    if out.startswith("-") and float(out) == 0:
        out = out[1:]  # no "−0.0"
    return out.replace("-", "−")


def mean_sd(mean, sd, unit: str = "", n=None) -> str:
    if not _finite(mean):
        return MISSING
    s = fmt(mean, unit)
    if _finite(sd):
        s += f" ± {fmt(sd, unit)}"
    if _finite(n):
        s += f" (n={int(n)})"
    return s


def fmt_p(p) -> str:
    if not _finite(p):
        return MISSING
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def fmt_g(g) -> str:
    if not _finite(g):
        return MISSING
    return (f"{g:.2f}" if abs(g) < 10 else f"{g:.1f}" if abs(g) < 1e4 else f"{g:.2e}").replace("-", "−")


def fmt_pct(v) -> str:
    return MISSING if not _finite(v) else f"{v:+.1f}".replace("-", "−")
