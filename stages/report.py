"""Stage `report`: the gait report → reports/gait_report.html (one self-contained page, figures embedded) and
reports/gait_report.pdf.

    python -m stages.report [--trials processed/trials --events processed/events --strides processed/strides
                             --comparison processed/comparison.json --out reports]

Sections: data summary, event detection accuracy, Tables 5-3/5-4 analogues, the curves of thesis
Figs. 5.5-5.18, and, once built, the single demonstration (Fig. 6.5), the robot's plan, CoG and CoP, the IK
errors and the feet relative to the pelvis (Fig. 6.6), and the survey of real captures on robots. Both files are written only once both are rendered; the same inputs give the same bytes.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

from pipeline.io.artifacts import write_bytes, write_text
from pipeline.report.html import render_html
from pipeline.report.pdf import render_pdf
from pipeline.report.sections import ReportContext, build_sections
from stages._cli import parser, run

log = logging.getLogger("stages.report")
TITLE = "Gait report: normal and robot-like walking"
SUBTITLE = ("Human motion capture analysed as in chapter 5 of J. Rosado's thesis (Adaptive Biped Locomotion "
            "from a Single Demonstration Using Motion Primitives).")


def main(args) -> int:
    ctx = ReportContext(paths={"trials": Path(args.trials), "events": Path(args.events),
                               "strides": Path(args.strides), "comparison": Path(args.comparison),
                               "demo": Path(args.demo), "robot_dir": Path(args.robots_out) / args.robot,
                               "survey": Path(args.survey)})
    sections = build_sections(ctx)
    n_fig = sum(len(s.figures) for s in sections)
    log.info("report: %d sections, %d figures", len(sections), n_fig)
    html = render_html(sections, title=TITLE, subtitle=SUBTITLE)
    pdf = render_pdf(sections, title=TITLE, subtitle=SUBTITLE)
    out = Path(args.out)
    write_text(out / "gait_report.html", html)
    write_bytes(out / "gait_report.pdf", pdf)
    log.info("%s, %s", out / "gait_report.html", out / "gait_report.pdf")
    return 0


def cli(argv=None) -> int:
    p = parser("report", __doc__)
    p.add_argument("--trials", default="processed/trials", help="folder of trial artifacts (ingest)")
    p.add_argument("--events", default="processed/events", help="folder of events artifacts (events)")
    p.add_argument("--strides", default="processed/strides", help="folder of strides artifacts (strides)")
    p.add_argument("--comparison", default="processed/comparison.json", help="comparison JSON (compare)")
    p.add_argument("--demo", default="processed/demo.npz", help="single demonstration (demo), if built")
    p.add_argument("--robot", default="g1", help="robot whose transfer to show, if built (default g1)")
    p.add_argument("--robots-out", default="processed/robots", help="folder of per-robot artifacts")
    p.add_argument("--survey", default="processed/survey/survey.json",
                   help="the survey's table of real captures on robots (stages.survey), if built")
    p.add_argument("--out", default="reports", help="output folder (default: reports)")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
