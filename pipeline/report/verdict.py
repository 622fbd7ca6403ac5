"""The report's first section (issue 20): one row per check, PASS or FAIL, the figure it was judged on and
the thesis' value beside it, so that whether the walk worked, and how it compares with the thesis, is on the
first screen. Each row is what a later section shows in full; a check whose artifacts are not built is left out.

- events: the trials with labelled events, pooled (counts summed): F1@50 ms ≥ :data:`EVENTS_MIN_F1` for
  foot strikes and for foot offs — the thesis reports no detector score;
- Tables 5-3 / 5-4: the sign of robot-like − normal of each parameter the thesis gives for both conditions
  matches the thesis', where the thesis' difference is at least :data:`ORDERING_MIN_REL` of its normal value
  (its double support, 20.9 vs 20.4 %, is not: its own stance figures, 58.6 vs 62.1 %, give 17.2 vs 24.2 %);
- IK (per robot): the plan's feet and CoG reached within :data:`IK_MAX_ERR_M` (thesis ch. 6.1.3's IK tracks them);
- replay and PyBullet (per robot, per gait): :func:`pipeline.validate.checks.folder_checks`, the checks `make
  all` ends with;
- Table 6-1 sweep (per robot): the rows that give a maximum, against the thesis' (every row);
- ch. 7 experiments (per robot): each experiment's own outcome;
- the balance layer (per robot, where it ran; issue 21's goals, not the thesis'): its PyBullet check's CoP error
  ≤ :data:`BALANCE_COP_MAX_M` RMS (raw, the low-passed figure beside it), every sweep row a maximum with it, and
  the push raised by it with phase reset at ≥ :data:`BALANCE_PUSH_SHARE` of the instants.
"""
from __future__ import annotations

from pathlib import Path

from pipeline.io import layout
from pipeline.io.artifacts import read_json
from pipeline.io.layout import RobotFolder
from pipeline.report.sections import Section, Table, Text, register
from pipeline.validate.checks import folder_checks

EVENTS_MIN_F1 = 0.95
IK_MAX_ERR_M = 1e-3
ORDERING_MIN_REL = 0.05   # thesis differences below this share of its normal value are not judged
BALANCE_COP_MAX_M = 0.025  # issue 21: the check's CoP tracking with the balance layer
BALANCE_PUSH_SHARE = 0.75  # issue 21: 12 of the 16 instants raised by the layer with phase reset


def _read(path: Path) -> dict | None:
    try:
        return read_json(path)
    except Exception:  # noqa: BLE001 - a broken artifact is its own section's business; here it is not built
        return None


def _events_row(folder: Path | None) -> list | None:
    if folder is None or not Path(folder).is_dir():
        return None
    kinds = ("foot_strike", "foot_off")
    counts = {k: [0, 0, 0] for k in kinds}       # TP, FP, FN at 50 ms, summed over trials
    err = {k: [0.0, 0] for k in kinds}           # absolute error × n, n
    trials = 0
    for f in layout.events_artifacts(Path(folder)):
        acc = (_read(f) or {}).get("accuracy") or {}
        if not all(k in acc for k in kinds):
            continue
        trials += 1
        for k in kinds:
            a = acc[k]["at50"]
            counts[k] = [c + int(a[x]) for c, x in zip(counts[k], ("tp", "fp", "fn"))]
            err[k] = [err[k][0] + float(acc[k]["mae_ms"]) * int(acc[k]["n"]), err[k][1] + int(acc[k]["n"])]
    if not trials:
        return None
    f1 = {k: 2 * tp / (2 * tp + fp + fn) if tp else 0.0 for k, (tp, fp, fn) in counts.items()}
    mae = {k: e / n if n else float("nan") for k, (e, n) in err.items()}
    ok = min(f1.values()) >= EVENTS_MIN_F1
    return ["Event detection (vs the files' labels)", ok,
            f"{trials} labelled trials, pooled: F1@50 ms {f1['foot_strike']:.3f} (strikes), "
            f"{f1['foot_off']:.3f} (offs); MAE {mae['foot_strike']:.1f} / {mae['foot_off']:.1f} ms "
            f"(pass: F1 ≥ {EVENTS_MIN_F1})", "— (not reported)"]


def _ordering_row(path: Path | None) -> list | None:
    doc = _read(Path(path)) if path is not None and Path(path).is_file() else None
    if not doc:
        return None
    a, b = doc.get("a", "normal"), doc.get("b", "robot-like")
    same = total = 0
    wrong = []
    for r in doc.get("rows", []):
        ta, tb, ma, mb = (r.get(k) for k in (f"thesis_{a}_mean", f"thesis_{b}_mean", f"{a}_mean", f"{b}_mean"))
        if None in (ta, tb, ma, mb) or abs(tb - ta) < ORDERING_MIN_REL * abs(ta):
            continue
        total += 1
        if (mb - ma) * (tb - ta) > 0:
            same += 1
        else:
            wrong.append(r["parameter"])
    if not total:
        return None
    fig = (f"{same} of {total} parameters differ in the thesis' direction ({b} vs {a}; those whose difference "
           f"in the thesis is ≥ {100 * ORDERING_MIN_REL:.0f} %)")
    if wrong:
        fig += f"; not: {', '.join(wrong[:4])}{' …' if len(wrong) > 4 else ''}"
    return ["Tables 5-3 / 5-4: normal vs robot-like", same == total, fig, "Tables 5-3, 5-4"]


def _robot_rows(folder: Path) -> list[list]:
    rf, name = RobotFolder(folder), folder.name
    rows = []
    ik = rf.ik.read_optional() if rf.ik.exists() else None
    if ik:
        err = max(float(ik.get("foot_pos_err_m", float("inf"))), float(ik.get("cog_err_m", float("inf"))))
        rows.append([f"{name}: CoG-Jacobian IK", err <= IK_MAX_ERR_M,
                     f"feet and CoG within {1e3 * err:.3f} mm of the plan", "ch. 6.1.3"])
    if rf.replay.exists() or rf.dynamics.exists():
        for c in folder_checks(folder):
            ref = "ch. 6.2 (ZMP in the support polygon)" if c.name.startswith("replay") else "ch. 6.3 (walks in simulation)"
            rows.append([f"{name}: {c.name}", c.ok, c.figure, ref])
    sweep = rf.sweep.read_optional() if rf.sweep.exists() else None
    if sweep and sweep.get("rows"):
        got = [r["row"] for r in sweep["rows"] if r.get("max") is not None]
        rows.append([f"{name}: Table 6-1 sweep", len(got) == len(sweep["rows"]),
                     f"{len(got)} of {len(sweep['rows'])} rows give a maximum ({', '.join(got) or 'none'})",
                     f"Table 6-1: all {len(sweep['rows'])} rows"])
    rows += _balance_rows(rf, name, sweep)
    if rf.experiments.is_dir():
        from pipeline.report.experiments import NAMES

        outcomes = {}
        for n in NAMES:
            doc = rf.experiment(n).read_optional() if rf.experiment(n).exists() else None
            if doc:
                outcomes[n] = doc.get("outcome")
        if outcomes:
            bad = [n for n, o in outcomes.items() if o != "ok"]
            rows.append([f"{name}: ch. 7 experiments", not bad,
                         f"{len(outcomes) - len(bad)} of {len(outcomes)} as in the thesis"
                         + (f"; not: {', '.join(bad)}" if bad else ""), "ch. 7 (Figs. 7.3-7.21)"])
    return rows


def _balance_rows(rf: RobotFolder, name: str, sweep: dict | None) -> list[list]:
    """The balance layer's rows (module docstring), from dynamics.json's, sweep.json's and push.json's
    ``balance`` entries; none where the layer did not run."""
    rows = []
    dyn = rf.dynamics.read_optional() if rf.dynamics.exists() else None
    bal = (dyn or {}).get("balance")
    if isinstance(bal, dict) and isinstance(bal.get("cop_rms_m"), (int, float)):
        ours = f"{1e3 * bal['cop_rms_m']:.1f} mm RMS"
        low = bal.get("cop_rms_filtered_m")
        if isinstance(low, (int, float)):
            ours += f" ({1e3 * low:.1f} mm low-passed at 10 Hz)"
        if bal.get("fell"):
            ours += "; fell"
        ref = f"≤ {1e3 * BALANCE_COP_MAX_M:.0f} mm RMS (issue 21)"
        if isinstance(dyn.get("cop_rms_m"), (int, float)):
            ref += f"; open loop {1e3 * dyn['cop_rms_m']:.1f} mm"
        rows.append([f"{name}: balance layer, CoP tracking", bal["cop_rms_m"] <= BALANCE_COP_MAX_M and not bal.get("fell"),
                     ours, ref])
    layered = [r for r in (sweep or {}).get("rows") or [] if isinstance(r, dict) and isinstance(r.get("balance"), dict)]
    if layered:
        got = [r["row"] for r in layered if r["balance"].get("max") is not None]
        rows.append([f"{name}: balance layer, Table 6-1 sweep", len(got) == len(layered),
                     f"{len(got)} of {len(layered)} rows give a maximum ({', '.join(got) or 'none'})",
                     f"all {len(layered)} rows (issue 21)"])
    push = rf.experiment("push").read_optional() if rf.experiment("push").exists() else None
    pb = ((push or {}).get("figures") or {}).get("balance")
    if isinstance(pb, dict) and pb.get("instants"):
        n, up = int(pb["instants"]), int(pb.get("instants_raised", 0))
        rows.append([f"{name}: balance layer, pushes", up >= BALANCE_PUSH_SHARE * n,
                     f"raised with phase reset at {up} of {n} instants (against the open loop without reset)",
                     f"≥ {BALANCE_PUSH_SHARE * n:g} of {n} (issue 21)"])
    return rows


@register
def verdict(ctx) -> list[Section]:
    from pipeline.report.validation import robot_dirs

    rows = [r for r in (_events_row(ctx.paths.get("events")), _ordering_row(ctx.paths.get("comparison")))
            if r is not None]
    for folder in robot_dirs(ctx):
        rows += _robot_rows(folder)
    if not rows:
        return []
    failed = sum(1 for r in rows if not r[1])
    head = (f"All {len(rows)} checks pass." if not failed else
            f"{failed} of {len(rows)} checks fail; the sections below show each in full.")
    table = Table(["check", "verdict", "ours", "thesis"],
                  [[r[0], "PASS" if r[1] else "FAIL", r[2], r[3]] for r in rows], align="llll")
    return [Section("Verdict", [Text(head), table], id="verdict")]
