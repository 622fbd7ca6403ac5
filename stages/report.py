"""Stage `report`: the gait report → reports/gait_report.html (one self-contained page, figures embedded) and
reports/gait_report.pdf.

    python -m stages.report [--trials processed/trials --events processed/events --strides processed/strides
                             --comparison processed/comparison.json --out reports]

Sections: data summary, event detection accuracy, Tables 5-3/5-4 analogues, the curves of thesis
Figs. 5.5-5.18, statistics across subjects (from the compare stage's subject_summary.csv), and, once built,
the single demonstration (Fig. 6.5), the robot's plan, CoG and CoP, the IK errors and the feet relative to the
pelvis (Fig. 6.6), and the survey of real captures on robots. Both files are written only once both are
rendered; the same inputs give the same bytes.
"""
from __future__ import annotations

import logging
import sys
from pathlib import Path

from pipeline.io import layout
from pipeline.io.artifacts import write_bytes, write_text
from pipeline.io.layout import RobotFolder
from pipeline.report.html import DPI, FigureImages, render_html
from pipeline.report.pdf import PRINT_DPI, render_pdf
from pipeline.report.sections import ReportContext, build_sections
from stages._cli import parser, run

log = logging.getLogger("stages.report")
TITLE = "Gait report: normal and robot-like walking"
SUBTITLE = ("Human motion capture analysed as in chapter 5 of J. Rosado's thesis (Adaptive Biped Locomotion "
            "from a Single Demonstration Using Motion Primitives).")


def main(args) -> int:
    ctx = ReportContext(paths={"trials": Path(args.trials), "events": Path(args.events),
                               "strides": Path(args.strides), "comparison": Path(args.comparison),
                               "demo": Path(args.demo), "robots": Path(args.robots_out),
                               "robot_dir": RobotFolder.of(args.robots_out, args.robot).path,
                               "survey": Path(args.survey), "report": Path(args.out), "subjects": args.subjects})
    sections = build_sections(ctx)
    n_fig = sum(len(s.figures) for s in sections)
    log.info("report: %d sections, %d figures", len(sections), n_fig)
    images = FigureImages((DPI, PRINT_DPI))      # each figure drawn once for the page and the PDF
    html = render_html(sections, title=TITLE, subtitle=SUBTITLE, images=images)
    pdf = render_pdf(sections, title=TITLE, subtitle=SUBTITLE, images=images)
    html_path, pdf_path = layout.report_files(Path(args.out))
    write_text(html_path, html)
    write_bytes(pdf_path, pdf)
    log.info("%s, %s", html_path, pdf_path)
    return 0


def cli(argv=None) -> int:
    p = parser("report", __doc__)
    p.add_argument("--trials", default=str(layout.TRIALS), help="folder of trial artifacts (ingest)")
    p.add_argument("--events", default=str(layout.EVENTS), help="folder of events artifacts (events)")
    p.add_argument("--strides", default=str(layout.STRIDES), help="folder of strides artifacts (strides)")
    p.add_argument("--comparison", default=str(layout.companion(layout.COMPARISON, ".json")),
                   help="comparison JSON (compare)")
    p.add_argument("--subjects", default=None,
                   help=f"the per-subject summary (compare; default {layout.SUBJECT_SUMMARY.name} beside --comparison)")
    p.add_argument("--demo", default=str(layout.DEMO), help="single demonstration (demo), if built")
    p.add_argument("--robot", default="g1",
                   help="a robot to show if built (default g1); every robot built in --robots-out is shown too")
    p.add_argument("--robots-out", default=str(layout.ROBOTS), help="folder of per-robot artifacts")
    p.add_argument("--survey", default=str(layout.survey_files(layout.SURVEY)[0].path),
                   help="the survey's table of real captures on robots (stages.survey), if built")
    p.add_argument("--out", default=str(layout.REPORTS), help=f"output folder (default: {layout.REPORTS})")
    return run(main, p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
