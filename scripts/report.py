#!/usr/bin/env python3
"""Writes one self-contained HTML page with the figures and tables of a triaxcal output folder.

    scripts/report.py DIR [--out DIR/report.html] [--lab METADATA_JSON ...]

Detects what DIR holds and reports every part it finds:
  run          curve.csv, or confining_<P>kPa/curve.csv (`triaxcal run`): settings, per-pressure
               summary, Mohr-Coulomb fit and peaks; figures: deviator (Fig. 6), volumetric strain
               (Fig. 8), excess pore pressure (Fig. 3), Mohr-Coulomb (Fig. 7), coordination number
               (Fig. 10), and with fields/ snapshots the velocity slice (Fig. 11) and force chains
               (Fig. 12);
  calibration  history.csv, conditions.csv and/or calibration.json (`triaxcal calibrate`, `triaxcal
               predict`): best evaluation, per-condition table, convergence and lab-vs-fit
               figures, the identifiability sensitivities (its sensitivity.csv);
  sweep        table.csv, or a sweep's sensitivity.csv (`triaxcal sweep`): sensitivity table,
               tornado or Morris figure, response scatter, the table of points. A calibration's
               sensitivity.csv (identifiability, rows per output) is not a sweep's.
--lab overlays laboratory tests (data/lab/<set>/<test_id>.json) on the run figures.

The page is one self-contained file: every figure is embedded as a PNG data URI and the styles are
inline, so it can be mailed or archived alone; nothing else is written beside it (the plot scripts
write the same figures as PNG files when they are wanted separately). A figure that cannot
be drawn is listed on the page under "Problems" and on stderr; the page is still written. Exit
code 2 when DIR is missing or holds nothing to report.

Python 3 standard library + matplotlib (Debian's python3-matplotlib); the plots are the functions
of scripts/plot/*.py, called directly.
"""

import argparse
import base64
import html
import json
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "plot"))

import calibration  # noqa: E402
import common  # noqa: E402
import coordination  # noqa: E402
import deviator  # noqa: E402
import force_chains  # noqa: E402
import mohr_coulomb  # noqa: E402
import pore_pressure  # noqa: E402
import sweep  # noqa: E402
import velocity_field  # noqa: E402
import volumetric  # noqa: E402

import numpy as np  # noqa: E402

SUMMARY_KEYS = [
    "status", "complete", "message", "confining_kPa", "particles", "porosity_generated",
    "porosity_consolidated",
    "consolidation_steps", "shear_steps", "peak_deviator_kPa", "axial_strain_at_peak_pct",
    "E50_MPa", "initial_modulus_MPa", "residual_deviator_kPa", "max_contraction_pct",
    "final_volumetric_strain_pct", "peak_excess_pore_pressure_kPa", "coordination_initial",
    "coordination_max", "coordination_final", "max_inertial_number", "wall_time_s",
    "particle_steps_per_s",
]
GOOD_STATUS = ("completed", "ok")  # calibrate/output/run_outputs.h: completed, stopped, unstable, ...

STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 72em; color: #222; padding: 0 1em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; margin-top: 2em; }
h3 { font-size: 1.05em; margin-top: 1.5em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.55em; text-align: right; }
th { background: #f2f2f2; } td.key, th.key { text-align: left; font-family: monospace; }
td.bad { background: #fde2e2; font-weight: bold; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; }
.problems { background: #fff4e5; border: 1px solid #f0b060; padding: 0.5em 1em; }
.note { color: #555; font-size: 0.9em; }
"""


class Page:
    """Collects sections, figures and problems; writes the HTML at the end."""

    def __init__(self, out_html):
        self.out_html = out_html
        self.folder = os.path.dirname(os.path.abspath(out_html))
        self.stem = os.path.splitext(os.path.basename(out_html))[0]
        self.parts = []
        self.problems = []
        self.figures = []

    def add(self, text):
        self.parts.append(text)

    def heading(self, level, text):
        self.add("<h%d>%s</h%d>" % (level, esc(text), level))

    def note(self, text):
        self.add('<p class="note">%s</p>' % esc(text))

    def figure(self, name, caption, make):
        """make(out_png) draws the figure, embedded in the page; failures are recorded."""
        with tempfile.TemporaryDirectory(prefix="triaxcal_report_") as scratch:
            png = os.path.join(scratch, "%s.png" % name)
            try:
                make(png)
            except common.InputError as e:
                self.problem("%s: %s" % (caption, e))
                return
            with open(png, "rb") as f:
                data = base64.b64encode(f.read()).decode("ascii")
        self.figures.append(name)
        self.add('<figure id="figure-%s"><img src="data:image/png;base64,%s" alt="%s">'
                 '<figcaption>%s</figcaption></figure>'
                 % (esc(name), data, esc(caption), esc(caption)))

    def problem(self, text):
        self.problems.append(text)
        print("report.py: warning: %s" % text, file=sys.stderr)

    def write(self, title, source_dir, build=None):
        body = ["<h1>%s</h1>" % esc(title),
                '<p class="note">Source folder: <code>%s</code></p>' % esc(source_dir),
                '<p class="note">Written by: %s</p>' % esc(build_line(build))]
        if self.problems:
            body.append('<div class="problems"><b>Problems</b><ul>%s</ul></div>' % "".join(
                "<li>%s</li>" % esc(p) for p in self.problems))
        page = ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                "<title>%s</title>\n<style>%s</style>\n</head>\n<body>\n%s\n%s\n</body>\n</html>\n"
                % (esc(title), STYLE, "\n".join(body), "\n".join(self.parts)))
        os.makedirs(self.folder, exist_ok=True)
        tmp = self.out_html + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(page)
        os.replace(tmp, self.out_html)
        return self.out_html


def esc(value):
    return html.escape(str(value), quote=True)


def cell(value):
    if isinstance(value, float):
        return common.fmt_num(value)
    if isinstance(value, (list, dict)):
        return esc(json.dumps(value))
    return esc(common.fmt_num(value))


def table_html(header, rows, key_columns=1, bad=None):
    """An HTML table; the first `key_columns` columns are left-aligned names.

    bad(row_index, column_index, value) -> True marks a cell in red.
    """
    out = ["<table><tr>%s</tr>" % "".join(
        '<th class="key">%s</th>' % esc(h) if k < key_columns else "<th>%s</th>" % esc(h)
        for k, h in enumerate(header))]
    for i, row in enumerate(rows):
        cells = []
        for k, value in enumerate(row):
            classes = []
            if k < key_columns:
                classes.append("key")
            if bad is not None and bad(i, k, value):
                classes.append("bad")
            attr = ' class="%s"' % " ".join(classes) if classes else ""
            cells.append("<td%s>%s</td>" % (attr, cell(value)))
        out.append("<tr>%s</tr>" % "".join(cells))
    out.append("</table>")
    return "".join(out)


def csv_table_html(table, limit=None):
    rows = table.rows if limit is None else table.rows[:limit]
    return table_html(table.columns, rows, key_columns=0)


def flatten(value, prefix=""):
    """[(key.path, value)] of a nested JSON object."""
    if isinstance(value, dict):
        out = []
        for k, v in value.items():
            out.extend(flatten(v, "%s.%s" % (prefix, k) if prefix else str(k)))
        return out
    return [(prefix, value)]


def mohr_coulomb_table(mc):
    """c, phi, R^2 (total and, when present, effective stress), then the other keys."""
    fits = [("total stress", mc)]
    if isinstance(mc.get("effective_stress"), dict):
        fits.append(("effective stress", mc["effective_stress"]))
    keys = ["cohesion_kPa", "friction_angle_deg", "r_squared", "fitted", "note"]
    rows = [[k] + [fit.get(k, "") for _, fit in fits] for k in keys
            if any(k in fit for _, fit in fits)]
    main = table_html(["quantity"] + [name for name, _ in fits], rows,
                      bad=lambda i, k, v: rows[i][0] == "fitted" and v is False)
    rest = [(k, v) for k, v in flatten({k: v for k, v in mc.items() if k not in keys and
                                        k != "effective_stress"})]
    return main + (details("All of mohr_coulomb.json", table_html(["key", "value"], rest))
                   if rest else "")


def details(summary_text, inner):
    return "<details><summary>%s</summary>%s</details>" % (esc(summary_text), inner)


# ----------------------------------------------------------------------------------------------
# What a folder holds


CALIBRATION_FILES = ("history.csv", "conditions.csv", "calibration.json")


# The files whose "triaxcal" object records the build that wrote them (calibrate/output/build_info.h),
# in the order the report looks for one.
BUILD_FILES = ("calibration.json", "sweep_summary.json", "summary.json")
BUILD_KEY = "triaxcal"


def find_build(folder):
    """The build object of the folder's first result file that records one, else None."""
    candidates = [os.path.join(folder, name) for name in BUILD_FILES]
    candidates += [os.path.join(folder, sub, "summary.json") for sub in sorted(os.listdir(folder))
                   if os.path.isdir(os.path.join(folder, sub))]
    for path in candidates:
        try:
            with open(path, encoding="utf-8") as f:
                build = json.load(f).get(BUILD_KEY)
        except (OSError, ValueError, AttributeError):
            continue
        if isinstance(build, dict):
            return build
    return None


def build_line(build):
    """'triaxcal 0.1.0 (GNU 12.2.0, Release, -march=native, SIMD path avx2-fma)', as --version."""
    if not build:
        return "a triaxcal that did not record its build (outputs written before it did)"
    parts = [str(build.get("compiler", "?")), str(build.get("build_type") or "no build type"),
             "-march=native" if build.get("march_native") else "portable (no -march=native)"]
    if build.get("sanitizers"):
        parts.append("sanitizers")
    parts.append("SIMD path %s" % build.get("simd_path", "?"))
    return "triaxcal %s (%s)" % (build.get("version", "?"), ", ".join(parts))


def detect(folder):
    def has(name):
        return os.path.isfile(os.path.join(folder, name))

    kinds = []
    if common.is_run_dir(folder):
        kinds.append("run")
    calibration_dir = any(has(f) for f in CALIBRATION_FILES)
    if calibration_dir:
        kinds.append("calibration")
    # A calibration writes a sensitivity.csv too (identifiability: one row per output), which
    # the sweep section would misread; only table.csv or a sweep folder's file make a sweep.
    if has("table.csv") or (has("sensitivity.csv") and not calibration_dir):
        kinds.append("sweep")
    return kinds


def _nonzero(run_set, column):
    for run in run_set.runs:
        if run.curve.has(column):
            v = run.curve.column(column)
            if (v[np.isfinite(v)] != 0).any():
                return True
    return False


def report_run(page, folder, lab_paths):
    run_set = common.load_run_set(folder)
    page.heading(2, "Triaxial run")
    description = run_set.description()
    page.note("%d confining pressure(s): %s kPa%s" % (
        len(run_set.runs), ", ".join(common.fmt_num(r.confining_kPa) for r in run_set.runs),
        "; " + description if description else ""))
    if run_set.resolved is not None:
        page.add(details("Settings (resolved.json)", table_html(
            ["key", "value"], flatten(run_set.resolved))))

    page.heading(3, "Summary per confining pressure")
    keys = [k for k in SUMMARY_KEYS if any(k in r.summary for r in run_set.runs)]
    for r in run_set.runs:
        keys += [k for k in r.summary if k not in keys and not isinstance(r.summary[k],
                                                                          (dict, list))]
    if any(r.summary for r in run_set.runs):
        rows = [[k] + [r.summary.get(k, "") for r in run_set.runs] for k in keys]
        page.add(table_html(["quantity"] + ["%s kPa" % common.fmt_num(r.confining_kPa)
                                            for r in run_set.runs], rows,
                            bad=lambda i, k, v: k > 0 and (
                                (rows[i][0] == "status" and v not in GOOD_STATUS)
                                or (rows[i][0] == "complete" and v is False))))
        notes = [(common.fmt_num(r.confining_kPa), n) for r in run_set.runs
                 for n in (r.summary.get("notes") or []) if isinstance(r.summary.get("notes"),
                                                                         list)]
        if notes:
            page.add("<p><b>Notes</b></p><ul>%s</ul>" % "".join(
                "<li>%s kPa: %s</li>" % (esc(p), esc(n)) for p, n in notes))
        definitions = next((r.summary["definitions"] for r in run_set.runs
                            if isinstance(r.summary.get("definitions"), dict)), None)
        if definitions:
            page.add(details("Definitions (summary.json)", table_html(
                ["quantity", "definition"], list(definitions.items()))))
    else:
        page.problem("%s: no summary.json" % folder)

    if run_set.mohr_coulomb is not None or run_set.peaks is not None:
        page.heading(3, "Peak strength and Mohr-Coulomb fit")
        if run_set.mohr_coulomb is not None:
            page.add(mohr_coulomb_table(run_set.mohr_coulomb))
        if run_set.peaks is not None:
            page.add(csv_table_html(run_set.peaks))

    labs = list(lab_paths or [])
    page.heading(3, "Figures")
    page.figure("deviator", "Deviator stress vs axial strain (Fig. 6)",
                lambda png: deviator.plot([folder], png, labs))
    if _nonzero(run_set, "volumetric_strain_pct"):
        page.figure("volumetric", "Volumetric strain vs axial strain (Fig. 8)",
                    lambda png: volumetric.plot([folder], png,
                                                _labs_with(labs, "volumetric_strain_pct")))
    else:
        page.note("Volumetric strain is 0 throughout (undrained: constant volume); no figure.")
    if _nonzero(run_set, "excess_pore_pressure_kPa"):
        page.figure("pore_pressure", "Excess pore pressure vs axial strain (Fig. 3)",
                    lambda png: pore_pressure.plot([folder], png,
                                                   _labs_with(labs, "excess_pore_pressure_kPa")))
    else:
        page.note("Excess pore pressure is 0 throughout (drained); no figure.")
    if len(run_set.runs) >= 2:
        page.figure("mohr_coulomb", "Peak strength vs confining pressure, Mohr-Coulomb (Fig. 7)",
                    lambda png: mohr_coulomb.plot([folder], png))
        mc = run_set.mohr_coulomb or {}
        if run_set.setting("test", "drainage") == "undrained" and \
                isinstance(mc.get("effective_stress"), dict):
            page.figure("mohr_coulomb_effective",
                        "Peak strength in effective stress (sigma3' = radial stress at the peak)",
                        lambda png: mohr_coulomb.plot([folder], png, envelope="effective"))
    page.figure("coordination", "Coordination number vs axial strain (Fig. 10)",
                lambda png: coordination.plot([folder], png))
    with_fields = [r for r in run_set.runs if os.path.isdir(r.fields_dir)]
    for run in with_fields:
        tag = "%skPa" % common.fmt_num(run.confining_kPa)
        where = common.pressure_label(run.confining_kPa)
        page.figure("velocity_field_%s" % tag, "Particle velocity slice, %s (Fig. 11)" % where,
                    lambda png, p=run.confining_kPa: velocity_field.plot(folder, png, p))
        page.figure("force_chains_%s" % tag, "Contact-force chains, %s (Fig. 12)" % where,
                    lambda png, p=run.confining_kPa: force_chains.plot(folder, png, p))
    if not with_fields:
        page.note("No fields/ snapshots: no velocity or force-chain figures.")


def _labs_with(lab_paths, column):
    """The lab tests that carry `column` (drained ones for volumetric strain, undrained for u)."""
    return [p for p in lab_paths if common.load_lab_test(p).curve.has(column)]


def report_identifiability(page, folder):
    """The calibration's sensitivity.csv (calibrate/fit/identifiability.h): each output's normalised
    sensitivity to each free parameter at the best point."""
    path = os.path.join(folder, "sensitivity.csv")
    if not os.path.isfile(path):
        return
    table = common.read_table(path, required=("output",))
    page.heading(3, "Identifiability: normalised sensitivities at the best point")
    page.add(details("sensitivity.csv (%d outputs x %d parameters)"
                     % (len(table), len(table.columns) - 1), csv_table_html(table)))


def report_calibration_summary(page, folder):
    """calibration.json: status and the best parameters with their uncertainty and flags."""
    path = os.path.join(folder, "calibration.json")
    if not os.path.isfile(path):
        return
    try:
        with open(path, encoding="utf-8") as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        page.problem("%s: %s" % (path, e))
        return
    page.heading(3, "Result (calibration.json)")
    page.add(table_html(["quantity", "value"], [
        [k, summary.get(k, "")] for k in ("status", "complete", "message", "best_evaluation",
                                          "best_objective", "wall_time_s") if k in summary],
        bad=lambda i, k, v: v is False))
    parameters = summary.get("parameters")
    if isinstance(parameters, dict) and parameters:
        keys = ["value", "lower", "upper", "standard_error", "relative_standard_error",
                "scatter_standard_error", "identifiable", "flags"]
        rows = [[name] + [p.get(k, "") if isinstance(p, dict) else "" for k in keys]
                for name, p in parameters.items()]
        page.add(table_html(["parameter"] + keys, rows,
                            bad=lambda i, k, v: keys[k - 1] == "identifiable" and v is False
                            if k > 0 else False))


def report_calibration(page, folder):
    page.heading(2, "Calibration")
    report_calibration_summary(page, folder)
    history_path = os.path.join(folder, "history.csv")
    if not os.path.isfile(history_path) and os.path.isfile(os.path.join(folder,
                                                                        "calibration.json")):
        page.note("No history.csv (the evaluation-by-evaluation table): no convergence figure.")
    elif os.path.isfile(history_path):
        history = calibration.load_history(folder)
        objective = history.column("objective")
        failed = int((~np.isfinite(objective)).sum())
        page.note("%d evaluations, %d without a finite objective." % (len(history), failed))
        best = calibration.best_evaluation(history)
        if best is not None:
            params = calibration.parameter_columns(history)
            page.heading(3, "Best evaluation")
            page.add(table_html(["quantity", "value"],
                                [["evaluation", best["evaluation"]],
                                 ["objective", best["objective"]]]
                                + [[p, best[p]] for p in params]))
        page.figure("calibration_convergence", "Objective and best so far vs evaluation",
                    lambda png: calibration.plot(folder, png, "convergence"))
    else:
        page.problem("%s: file not found" % history_path)
    if os.path.isfile(os.path.join(folder, "conditions.csv")):
        try:
            conditions = calibration.load_conditions(folder)
        except common.InputError as e:
            page.problem(str(e))
            conditions = None
    else:
        conditions = None
    if conditions is not None:
        page.heading(3, "Conditions")
        rows = []
        for c in conditions:
            lab_q = float(np.nanmax(c.lab.curve.column("deviator_kPa")))
            fit_q = float(np.nanmax(c.fit_curve.column("deviator_kPa")))
            rows.append([c.name, c.lab.label, c.confining_kPa, c.drainage, lab_q, fit_q,
                         100.0 * (fit_q - lab_q) / lab_q if lab_q else math.nan])
        page.add(table_html(["condition", "lab test", "confining (kPa)", "drainage",
                             "lab peak q (kPa)", "DEM fit peak q (kPa)", "difference (%)"],
                            rows, key_columns=2))
        page.add('<p class="note">%s</p>' % "<br>".join(
            esc(line) for line in common.lab_sources_caption([c.lab for c in conditions])
            .splitlines()))
        page.figure("calibration_fit", "Laboratory curves and fitted DEM curves per condition",
                    lambda png: calibration.plot(folder, png, "fit"))
    report_identifiability(page, folder)


def report_sweep(page, folder):
    page.heading(2, "Sensitivity sweep")
    table_path = os.path.join(folder, "table.csv")
    sens_path = os.path.join(folder, "sensitivity.csv")
    if os.path.isfile(sens_path):
        sens = sweep.load_sensitivity(folder)
        for index, name, plot_kind in ((0, "normalised OAT slope", "tornado"),
                                       (1, "Morris \u03bc*", "morris")):
            if not sweep.has_measure(sens, index):
                continue
            responses = sweep.responses_with(sens, index)
            params = []
            for r in responses:
                params += [p for p in sens[r] if p not in params]
            rows = []
            for p in params:
                row = [p]
                for r in responses:
                    v = sens[r].get(p)
                    if v is None or not math.isfinite(v[index]):
                        row.append("")
                    elif index == 1 and math.isfinite(v[2]):
                        row.append("%s (\u03c3 %s)" % (common.fmt_num(v[1]),
                                                       common.fmt_num(v[2])))
                    else:
                        row.append(v[index])
                rows.append(row)
            page.heading(3, "Sensitivity: %s" % name)
            page.add(table_html(["parameter"] + responses, rows))
            page.figure("sweep_%s" % plot_kind, "Sensitivity (%s)" % name,
                        lambda png, k=plot_kind: sweep.plot(folder, png, k))
    else:
        page.problem("%s: file not found" % sens_path)
    if os.path.isfile(table_path):
        table = sweep.load_table(folder)
        page.figure("sweep_scatter", "Responses against parameters",
                    lambda png: sweep.plot(folder, png, "scatter"))
        page.add(details("Table of points (table.csv, %d rows)" % len(table),
                         csv_table_html(table)))
    else:
        page.problem("%s: file not found" % table_path)


def make_report(folder, out=None, lab_paths=()):
    common.require_dir(folder)
    kinds = detect(folder)
    if not kinds:
        raise common.InputError(
            "%s: nothing to report (no run output: curve.csv or confining_<P>kPa/curve.csv; no "
            "calibration: history.csv, conditions.csv; no sweep: table.csv, sensitivity.csv)%s"
            % (folder, common.batch_hint(folder)))
    out = out or os.path.join(folder, "report.html")
    page = Page(out)
    sections = {"run": lambda: report_run(page, folder, lab_paths),
                "calibration": lambda: report_calibration(page, folder),
                "sweep": lambda: report_sweep(page, folder)}
    for kind in kinds:
        try:
            sections[kind]()
        except common.InputError as e:
            page.problem(str(e))
    name = os.path.basename(os.path.normpath(os.path.abspath(folder)))
    return page.write("triaxcal report: %s (%s)" % (name, ", ".join(kinds)), folder,
                      find_build(folder))


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir", metavar="DIR",
                        help="output folder of triaxcal run, calibrate or sweep")
    parser.add_argument("--out", help="HTML page to write (default: DIR/report.html); its "
                                      "figures are embedded")
    parser.add_argument("--lab", nargs="+", default=[], metavar="METADATA_JSON",
                        help="laboratory tests to overlay on the run figures")
    args = parser.parse_args(argv)
    for p in args.lab:
        common.load_lab_test(p)  # fail early on a bad --lab file
    return make_report(args.dir, args.out, args.lab)


if __name__ == "__main__":
    common.cli(main)
