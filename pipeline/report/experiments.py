"""Report section of the adaptive-locomotion experiments of thesis ch. 7 (:mod:`pipeline.control.experiments`).

Inputs (``ctx.paths``): ``robots`` and/or ``robot_dir``, as :mod:`pipeline.report.validation`. In a robot folder,
``experiments/<name>.json`` (schema ``experiment/1``: ``robot``, ``name``, ``short``, ``inputs``, ``outcome``,
``figures``, ``thesis``, ``boxes``, ``series``, ``png``; where rendered ``robot_png``, ``robot_gif`` and
``robot_caption``) and its plot ``experiments/<name>.png``, then the robot drawn with its meshes in the run the
plot shows (:func:`pipeline.report.validation._mesh_blocks`), for
the names of :data:`NAMES` (the registry :data:`~pipeline.control.experiments.EXPERIMENTS`, in its order). A missing file drops its part; another schema is skipped with a
warning; no file at all, no section.

Per experiment, the ``thesis`` values are flattened to dotted keys ("max_height_m.discrete") and ours are read
at the same path of ``figures`` (or with a dot for an underscore: ``fig_7_21_force_n`` ↔ ``fig_7_21.force_n``);
our values without a thesis one follow. Units from the key's suffix: ``_m`` shown in cm, ``_n`` in N,
``_n_per_kg`` in N/kg, ``_kg`` in kg, ``_s`` in s, ``_deg`` in degrees; "—" for a value we do not have, "none" for
a null one.
"""
from __future__ import annotations

import logging
import math
from pathlib import Path

from pipeline.control.experiments import EXPERIMENTS
from pipeline.control.experiments.push import forward_criterion_met
from pipeline.thesis_reference import ASTI_MASS_KG, CH7_PUSH_FORCE_N
from pipeline.report.sections import Section, Table, Text, register
from pipeline.io.layout import RobotFolder
from pipeline.report.validation import _image_figure, _mesh_blocks, robot_dirs

log = logging.getLogger(__name__)

NAMES = tuple(EXPERIMENTS)   # the thesis' order; each entry's title, figures and key figure make its report row
ASTI_PUSH_N = CH7_PUSH_FORCE_N
# key suffix → scale, format, unit (the first match of the key's last segment with a suffix)
UNITS = (("_n_per_kg", 1.0, ".2f", "N/kg"), ("_kg", 1.0, ".1f", "kg"), ("_ms", 1.0, ".0f", "ms"),
         ("_m", 100.0, ".1f", "cm"), ("_n", 1.0, ".0f", "N"), ("_deg", 1.0, ".1f", "°"), ("_s", 1.0, ".2f", "s"))
_ABSENT = object()


def flatten(d: dict, prefix: str = "") -> dict:
    """Nested dicts → {dotted key: leaf}."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def lookup(d, path: str):
    """The value at a dotted path of nested dicts, or ``_ABSENT``."""
    for k in path.split("."):
        if not isinstance(d, dict) or k not in d:
            return _ABSENT
        d = d[k]
    return d


def _unit(key: str) -> tuple[float, str, str]:
    for seg in reversed(key.split(".")):
        for suffix, scale, f, unit in UNITS:
            if seg.endswith(suffix):
                return scale, f, unit
    return 1.0, ".3g", ""


def _num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def bare(key: str, v) -> str:
    """A number in the unit of ``key``, without the unit ("—" if not a finite number)."""
    if not _num(v):
        return "—"
    scale, f, _ = _unit(key)
    return format(v * scale, f)


def fmt(key: str, v) -> str:
    """A value for the tables, with the unit of ``key``: "—" absent, "none" null, yes/no, lists joined."""
    if v is _ABSENT:
        return "—"
    if v is None:
        return "none"
    if isinstance(v, bool):
        return "yes" if v else "no"
    unit = _unit(key)[2]
    sep = "" if unit in ("", "°") else " "
    if isinstance(v, (list, tuple)):
        if any(isinstance(x, (dict, list, tuple)) for x in v):
            return f"({len(v)} entries)"
        return ", ".join(bare(key, x) if _num(x) else fmt(key, x) for x in v) + (sep + unit if v else "")
    if isinstance(v, (int, float)):
        return bare(key, v) + (sep + unit if _num(v) else "")
    return str(v)


def _figures(name: str, doc: dict) -> dict:
    """``figures``, for push with the Fig. 7.21 force also per kg (``fig_7_21.force_n_per_kg``), as the thesis'."""
    figs = dict(doc.get("figures") or {})
    f21, mass = (figs.get("fig_7_21") or {}).get("force_n"), figs.get("mass_kg")
    if name == "push" and _num(f21) and _num(mass) and mass > 0:
        figs["fig_7_21"] = {**figs["fig_7_21"], "force_n_per_kg": f21 / mass}
    return figs


def _comparison(name: str, doc: dict) -> Table:
    """Every thesis value beside ours at the same dotted path (a dot may stand for an underscore of the thesis'
    key: ``fig_7_21_force_n`` ↔ ``fig_7_21.force_n``), then our other scalars."""
    figs, thesis = flatten(_figures(name, doc)), flatten(doc.get("thesis") or {})
    alias = {k.replace(".", "_"): k for k in figs}
    rows, used = [], set()
    for k, v in thesis.items():
        ours = k if k in figs else alias.get(k)
        used.add(ours)
        rows.append([k, fmt(k, v), fmt(k, figs[ours]) if ours else "—"])
    for k, v in figs.items():   # ours without a thesis value: scalars and lists of numbers only (the balance
        #                           layer's figures have a table of their own)
        if k not in used and not isinstance(v, dict) and not k.startswith("balance.") and \
                not (isinstance(v, (list, tuple)) and (not v or any(isinstance(x, dict) for x in v))):
            rows.append([k, "—", fmt(k, v)])
    return Table(["quantity", "thesis", "ours"], rows, caption=f"{EXPERIMENTS[name].title}: ours vs thesis", align="lll")


def _of_direction(counts, gains: list[dict]) -> str:
    """"forward 5 of 8, backward 1 of 8" from the experiment's per-direction ``counts`` ({direction: k}) and the
    instants of each direction in ``gains``; "" without counts (an older experiment file)."""
    if not isinstance(counts, dict):
        return ""
    dirs = sorted(counts, key=lambda d: (d != "forward", d))
    return ", ".join(f"{d} {counts[d]} of {sum(1 for g in gains if g.get('direction') == d)}" for d in dirs)


def _push_blocks(doc: dict) -> list:
    """The gains of phase resetting per instant, the Δt sweep, and the Fig. 7.21 push beside the thesis'."""
    figs, thesis = doc.get("figures") or {}, doc.get("thesis") or {}
    mass = figs.get("mass_kg") if _num(figs.get("mass_kg")) and figs["mass_kg"] > 0 else None
    kg = lambda f: bare("_n_per_kg", f / mass) if mass and _num(f) else "—"  # noqa: E731
    ms = lambda t: bare("_ms", 1e3 * t) if _num(t) else "—"  # noqa: E731
    gains = [g for g in figs.get("gains") or [] if isinstance(g, dict)]
    out = []
    if gains:
        def early(g):
            n = g.get("early_contacts_with_reset")
            return str(n) if _num(n) else "—"

        raised = _of_direction(figs.get("instants_raised_by_direction"), gains)
        no_early = figs.get("instants_without_early_contact_by_direction")
        quiet = _of_direction(no_early, gains) if isinstance(no_early, dict) and any(no_early.values()) else ""
        out.append(Table(["direction", "after left foot-off [ms]", "without reset [N]", "with reset [N]",
                          "gain [N]", "with reset [N/kg]", "gain [N/kg]", "early contacts, with reset"],
                         [[str(g.get("direction", "")), ms(g.get("after_foot_off_s")),
                           *(bare("_n", g.get(k)) for k in ("without_n", "with_n", "gain_n")),
                           kg(g.get("with_n")), kg(g.get("gain_n")), early(g)] for g in gains],
                         caption="Largest push survived (0.1 s at the CoM), without and with phase resetting",
                         notes=f"Raised by the reset at {figs.get('instants_raised', '—')} of "
                               f"{figs.get('instants', len(gains))} instants ("
                               + (f"{raised}; " if raised else "") + "Fig. 7.20 analogue)."
                               + _push_criterion(figs.get("instants_raised_by_direction"), gains)
                               + (f" No contact came sooner than expected after the push at {quiet}: there the "
                                  "reset, which acts on early contacts only, leaves the run as it is without it."
                                  if quiet else "")))
    out.extend(_push_balance_blocks(figs.get("balance"), ms, kg))
    sweep = [d for d in figs.get("delay_sweep") or [] if isinstance(d, dict)]
    if sweep:
        out.append(Table(["reset delay Δt [ms]", "largest push [N]"],
                         [[ms(d.get("delay_s")), bare("_n", d.get("max_force_n"))] for d in sweep],
                         caption="Delay of the phase reset (Δt of eq. 7.1), forward push at the middle instant"))
    f21 = (figs.get("fig_7_21") or {}).get("force_n")
    tn, tm = thesis.get("fig_7_21_force_n", ASTI_PUSH_N), thesis.get("asti_mass_kg", ASTI_MASS_KG)
    if _num(f21):
        robot = f"the {fmt('_kg', mass)} robot" if mass else "the robot"
        out.append(Text(f"Fig. 7.21 analogue: {fmt('_n', f21)} ({kg(f21)} N/kg) on {robot}, the largest forward "
                        f"push survived with phase resetting at the middle instant, against the thesis' "
                        f"{fmt('_n', tn)} on Asti's {fmt('_kg', tm)} ({bare('_n_per_kg', tn / tm)} N/kg)."))
    return out


def _push_criterion(counts, gains: list[dict]) -> str:
    """The thesis' criterion for Fig. 7.20 and whether it is met: phase resetting raises the tolerated forward
    push at most instants (7.5.2 and 7.6 claim it for pushes in the direction of locomotion; the backward gains
    are measured beside it); "" without per-direction counts (an older experiment file)."""
    n = sum(1 for g in gains if g.get("direction") == "forward")
    if not isinstance(counts, dict) or not _num(counts.get("forward")) or n == 0:
        return ""
    met = forward_criterion_met(counts["forward"], n)
    return (f" The thesis' criterion (7.5.2, 7.6): the reset raises the tolerated forward push at most "
            f"instants; {'met' if met else 'not met'} here ({counts['forward']} of {n} forward). The backward "
            f"pushes are measured beside it; the thesis claims nothing for them.")


def _push_balance_blocks(bal, ms, kg) -> list:
    """The push bisected again with the balance layer under the controller (issue 21; ``figures.balance``), per
    instant beside the open loop without reset; nothing when the experiment ran open loop only."""
    gains = [g for g in (bal or {}).get("gains") or [] if isinstance(g, dict)] if isinstance(bal, dict) else []
    if not gains:
        return []
    raised = _of_direction(bal.get("instants_raised_by_direction"), gains)
    on = _layer_gains(bal)
    return [Table(["direction", "after left foot-off [ms]", "open loop, no reset [N]", "layer [N]",
                   "layer + reset [N]", "gain [N]", "gain [N/kg]"],
                  [[str(g.get("direction", "")), ms(g.get("after_foot_off_s")),
                    *(bare("_n", g.get(k)) for k in ("open_loop_n", "layer_n", "layer_and_reset_n", "gain_n")),
                    kg(g.get("gain_n"))] for g in gains],
                  caption="Largest push survived with the balance layer under the controller, beside the open "
                          "loop without phase reset (one run)",
                  notes=f"Raised by the layer with phase reset at {bal.get('instants_raised', '—')} of "
                        f"{bal.get('instants', len(gains))} instants" + (f" ({raised})" if raised else "")
                        + f"; by the layer alone at {bal.get('instants_raised_by_layer_alone', '—')}. "
                          f"The layer's gains: {on}.")]


def _layer_gains(bal: dict) -> str:
    """The balance layer's active gains from its settings ("foot_force_gain 0.1"), "—" without."""
    settings = bal.get("settings") if isinstance(bal.get("settings"), dict) else {}
    return ", ".join(f"{k} {v:g}" for k, v in settings.items() if _num(v) and k.endswith("gain") and v) or "—"


def _strategy_rank(name: str) -> tuple:
    """The step-up strategies in the thesis' order (7.3.1-7.3.2), others after them by name."""
    order = ("none", "rhythmic", "discrete")
    return (order.index(name) if name in order else len(order), name)


def _terrain_balance_blocks(name: str, figs: dict) -> list:
    """Step-up's largest heights and the stairs' outcomes with the balance layer under the controller, beside
    the open loop (issue 21; ``figures.balance``); nothing when the experiment ran open loop only."""
    bal = figs.get("balance")
    if not isinstance(bal, dict):
        return []
    notes = f"The layer's gains: {_layer_gains(bal)}."
    if name == "step_up":
        open_h, lay_h = figs.get("max_height_m") or {}, bal.get("max_height_m") or {}
        cm = lambda h: bare("_m", h) if _num(h) else "none"  # noqa: E731
        return [Table(["strategy", "open loop [cm]", "with the balance layer [cm]"],
                      [[st, cm(open_h.get(st)), cm(lay_h[st])] for st in sorted(lay_h, key=_strategy_rank)],
                      caption="Largest block walked over with the balance layer under the controller, beside the "
                              "open loop (one run)", notes=notes)]
    rows = []
    for key, label in (("with_reset", "with reset"), ("without_reset", "without reset")):
        a, b = figs.get(key) or {}, bal.get(key) or {}
        yn = lambda x: "yes" if x.get("completed") else "no"  # noqa: E731
        seeds = lambda x: (f"{x['seeds_completed']} of {figs.get('seeds')}"  # noqa: E731
                           if _num(x.get("seeds_completed")) else "—")
        rows.append([label, yn(a), yn(b), seeds(a), seeds(b)])
    return [Table(["phase reset", "completed, open loop", "completed, with the layer", "seeds completed, open loop",
                   "seeds completed, with the layer"], rows,
                  caption="Stairs with the balance layer under the controller, beside the open loop (one run)",
                  notes=notes)]


def _summary_row(name: str, doc: dict) -> list[str]:
    label, ours, theirs = EXPERIMENTS[name].key
    return [EXPERIMENTS[name].title, str(doc.get("outcome", "—")), label, fmt(ours, lookup(_figures(name, doc), ours)),
            fmt(theirs, lookup(doc.get("thesis") or {}, theirs))]


def _mesh_captions(name: str, doc: dict, robot: str) -> tuple[str, str, str]:
    """The captions of an experiment's mesh renders (snapshots, their title, the animation): which run they
    draw (the document's ``robot_caption``) and what the colours are."""
    run = str(doc.get("robot_caption") or "the run of the figure above")
    key = "ochre boxes may be stood on, teal ones are obstacles" + ("; the arrow is the push" if name == "push" else "")
    title = EXPERIMENTS[name].title
    return (f"{title}: {robot} with its own meshes in PyBullet at four instants of {run} ({key}).",
            f"{title}, the simulated robot",
            f"{title}: {robot} in PyBullet, {run} (its URDF meshes, the simulated pose; {key}).")


def experiments_section(folder: Path) -> list[Section]:
    rf = RobotFolder(folder)
    d = rf.experiments
    if not d.is_dir():
        return []
    docs = {n: doc for n in NAMES if (doc := rf.experiment(n).read_optional()) is not None}
    if not docs:
        return []
    robot = next((doc.get("robot") for doc in docs.values() if doc.get("robot")), folder.name)
    short = [n for n, doc in docs.items() if doc.get("short")]
    blocks = [
        Text(f"The online controller of thesis ch. 7 (pipeline.control) run on {robot} in PyBullet: coupled leg "
             f"oscillators (eq. 7.1) with phase reset on foot contact, the gait DMPs modulated by the directives "
             f"of each experiment's planner (step length, clearance, hip height, lateral offset, the discrete "
             f"primitive, curvature), leg IK, joint position targets; no postural feedback. Terrain is perceived "
             f"with noise; block heights and push forces are bisected, obstacle heights run on a 1 cm grid. "
             + (f"Short version (fewer bisection steps and push instants) for: {', '.join(short)}. " if short
                else "Full version (not the short one of the tests). ")),
        Table(["experiment", "outcome", "key figure", "ours", "thesis"],
              [_summary_row(n, doc) for n, doc in docs.items()], caption="Experiments of ch. 7", align="lllll"),
    ]
    for n, doc in docs.items():
        blocks.append(_comparison(n, doc))
        if n == "push":
            blocks.extend(_push_blocks(doc))
        elif n in ("step_up", "stairs"):
            blocks.extend(_terrain_balance_blocks(n, doc.get("figures") or {}))
        png = d / str(doc["png"]) if doc.get("png") else rf.experiment_png(n).path
        if png.is_file():
            try:
                blocks.append(_image_figure(png, f"{EXPERIMENTS[n].title} on {robot} (outcome: {doc.get('outcome', '—')}).",
                                            title=EXPERIMENTS[n].title, ref=EXPERIMENTS[n].thesis_figures))
            except (OSError, ValueError, SyntaxError) as exc:
                log.warning("report: %s skipped (%s)", png, exc)
        blocks.extend(_mesh_blocks(d, doc, *_mesh_captions(n, doc, robot)))
    return [Section(f"Adaptive locomotion experiments (thesis ch. 7): {robot}", blocks)]


@register
def experiment_sections(ctx) -> list[Section]:
    """Per robot folder with experiment results, one section."""
    out: list[Section] = []
    for folder in robot_dirs(ctx):
        out.extend(experiments_section(folder))
    return out
