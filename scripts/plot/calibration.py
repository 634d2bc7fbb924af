#!/usr/bin/env python3
"""Calibration figures: convergence of the objective, or lab-vs-fit panels per condition.

    scripts/plot/calibration.py CAL_DIR [--kind convergence|fit] [--out PNG]

CAL_DIR is the output folder of `triaxcal calibrate`:
  history.csv              evaluation, objective, best_objective, then one column per parameter;
  conditions.csv           condition, lab_metadata, confining_kPa, drainage;
  fit/<condition>/curve.csv  the simulated curve at the best parameters (run curve.csv format).

--kind convergence (default)  the objective of every evaluation (points) and the best so far (step
                              line) against the evaluation number; evaluations without a finite
                              objective (failed runs) are marked with red crosses at the top.
--kind fit                    one column per condition (five a band, further bands below):
                              deviator stress (top) and volumetric strain (drained) or excess pore
                              pressure (undrained) (bottom) against axial strain, the lab curve as
                              markers labelled "lab: <test_id> (<data set>)" (a twin's:
                              "SYNTHETIC reference") and the fitted DEM curve
                              as a line ("DEM prediction" in a `triaxcal predict` folder,
                              one with prediction_table.csv).
The lab test of a condition is a lab metadata JSON (format triaxcal-lab-test/1) found in
fit/<condition>/ if there is one, else conditions.csv's lab_metadata, resolved as an absolute path,
relative to CAL_DIR, to the working directory, or to any folder above CAL_DIR (so a
repository-relative data/lab/... path works from inside the repository).
Writes <CAL_DIR>/calibration_<kind>.png unless --out is given.
"""

import argparse
import os

import numpy as np

import common

KINDS = ("convergence", "fit")
SECOND_ROW = {"drained": ("volumetric_strain_pct", "volumetric strain \u03b5\u1d65 (%)"),
              "undrained": ("excess_pore_pressure_kPa", "excess pore pressure \u0394u (kPa)")}


class Condition:
    def __init__(self, name, lab, fit_curve, confining_kPa, drainage, fit_dir):
        self.name = name
        self.lab = lab
        self.fit_curve = fit_curve
        self.confining_kPa = confining_kPa
        self.drainage = drainage
        self.fit_dir = fit_dir


def load_history(cal_dir):
    return common.read_table(os.path.join(cal_dir, "history.csv"),
                             required=("evaluation", "objective"))


def parameter_columns(history):
    return [c for c in history.columns if c not in ("evaluation", "objective", "best_objective")
            and history.is_numeric(c)]


def phases(history):
    """Each evaluation's phase ("optimisation", "identifiability", "scatter"), or all
    "optimisation" for a history without the column."""
    rows = history.row_dicts()
    return np.array([r.get("phase", "optimisation") or "optimisation" for r in rows])


def best_evaluation(history):
    """The optimisation row (dict of text) with the smallest finite objective, or None.
    Identifiability points are not candidates of the search, and scatter points are simulated
    on other packings, so neither can be the calibration's best (calibration.json agrees)."""
    objective = history.column("objective")
    candidate = np.isfinite(objective) & (phases(history) == "optimisation")
    if not candidate.any():
        return None
    k = int(np.argmin(np.where(candidate, objective, np.inf)))
    return history.row_dicts()[k]


def _lab_in_fit_dir(fit_dir):
    if not os.path.isdir(fit_dir):
        return None
    for entry in sorted(os.listdir(fit_dir)):
        if entry.endswith(".json") and entry != "summary.json":
            path = os.path.join(fit_dir, entry)
            meta = common.read_json(path)
            if isinstance(meta, dict) and meta.get("format") == common.LAB_FORMAT:
                return path
    return None


def load_conditions(cal_dir):
    path = os.path.join(cal_dir, "conditions.csv")
    t = common.read_table(path, required=("condition", "lab_metadata", "confining_kPa",
                                          "drainage"))
    pressures = t.column("confining_kPa")
    out = []
    for name, reference, pressure, drainage in zip(t.text("condition"), t.text("lab_metadata"),
                                                   pressures, t.text("drainage")):
        fit_dir = os.path.join(cal_dir, "fit", name)
        lab_path = _lab_in_fit_dir(fit_dir) or common.resolve_path(reference, cal_dir)
        if lab_path is None:
            raise common.InputError(
                "%s: condition %s: lab_metadata '%s' not found (tried absolute, relative to %s, "
                "to the working directory and to the folders above)" % (path, name, reference,
                                                                         cal_dir))
        lab = common.load_lab_test(lab_path)
        fit_curve = common.read_table(os.path.join(fit_dir, common.CURVE_FILE),
                                      required=("axial_strain_pct", "deviator_kPa"))
        out.append(Condition(name, lab, fit_curve, float(pressure), drainage.strip(), fit_dir))
    if not out:
        raise common.InputError("%s: no conditions" % path)
    return out


def plot_convergence(cal_dir, out):
    history = load_history(cal_dir)
    evaluation = history.column("evaluation")
    objective = history.column("objective")
    finite = np.isfinite(objective)
    if history.has("best_objective"):
        best = history.column("best_objective")
    else:
        best = np.fmin.accumulate(np.where(finite, objective, np.inf))
    fig, axes = common.new_figure()
    ax = axes[0][0]
    phase = phases(history)
    styles = {"optimisation": ("o", "0.55", "objective of each evaluation"),
              "identifiability": ("^", "#ff7f0e", "finite-difference point (identifiability)"),
              "scatter": ("s", "#2ca02c", "other packing (sample scatter; not comparable)")}
    for name, (marker, color, label) in styles.items():
        shown_phase = finite & (phase == name)
        if shown_phase.any():
            ax.plot(evaluation[shown_phase], objective[shown_phase], marker, color=color,
                    markersize=4, label=label)
    shown = np.isfinite(best)
    ax.step(evaluation[shown], best[shown], where="post", color="#1f77b4", linewidth=1.8,
            label="best so far")
    values = objective[finite]
    if values.size and values.min() > 0 and values.max() / values.min() > 20:
        ax.set_yscale("log")
    if (~finite).any():
        top = float(values.max()) if values.size else 1.0
        ax.plot(evaluation[~finite], np.full((~finite).sum(), top), "x", color="#d62728",
                markersize=7, markeredgewidth=1.5, clip_on=False,
                label="failed evaluation (no finite objective), drawn at the top")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("objective (-)")
    row = best_evaluation(history)
    title = "Calibration convergence"
    if row is not None:
        title += ": best %s at evaluation %s" % (common.fmt_num(float(row["objective"])),
                                                  row["evaluation"])
    ax.set_title(title, fontsize=11)
    ax.grid(True, color="0.9", linewidth=0.6)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return common.save_figure(fig, out)


def is_prediction(cal_dir):
    """A `triaxcal predict` folder: the curves are the calibrated parameters on tests they were
    not fitted to, and the figure must not call them a fit."""
    return os.path.isfile(os.path.join(cal_dir, "prediction_table.csv"))


# At most this many conditions side by side, then another band of two rows below: 25 lab tests
# in one row made the panels too narrow to read.
FIT_COLUMNS = 5


def plot_fit(cal_dir, out):
    conditions = load_conditions(cal_dir)
    prediction = is_prediction(cal_dir)
    n = len(conditions)
    columns = min(n, FIT_COLUMNS)
    bands = (n + columns - 1) // columns
    fig, axes = common.new_figure(2 * bands, columns,
                                  figsize=(max(6.4, 3.3 * columns + 0.6), 6.4 * bands))
    for j in range(n - (bands - 1) * columns, columns):  # the last band's empty places
        for row in axes[-2:]:
            row[j].set_visible(False)
    for index, cond in enumerate(conditions):
        band, j = divmod(index, columns)
        colour = common.pressure_colour(cond.confining_kPa)
        second = SECOND_ROW.get(cond.drainage, SECOND_ROW.get(cond.lab.drainage))
        if second is None:
            raise common.InputError("%s/conditions.csv: condition %s: drainage '%s' must be "
                                    "drained or undrained" % (cal_dir, cond.name, cond.drainage))
        rows = [("deviator_kPa", "deviator stress q (kPa)"), second]
        for i, (column, label) in enumerate(rows):
            ax = axes[2 * band + i][j]
            if cond.lab.curve.has(column):
                common.plot_lab_curve(ax, cond.lab, "axial_strain_pct", column,
                                      with_pressure=False)
            else:
                ax.text(0.5, 0.9, "lab test has no %s" % column, transform=ax.transAxes,
                        ha="center", fontsize=7, color="0.4")
            if cond.fit_curve.has(column):
                ax.plot(cond.fit_curve.column("axial_strain_pct"), cond.fit_curve.column(column),
                        "-", color=colour, linewidth=1.8,
                        label="DEM prediction" if prediction else "DEM fit")
            ax.axhline(0.0, color="0.75", linewidth=0.6, zorder=0)
            ax.grid(True, color="0.9", linewidth=0.6)
            ax.tick_params(labelsize=8)
            if j == 0 or rows[i][0] != "deviator_kPa":
                ax.set_ylabel(label, fontsize=8.5)
            if i == 0:
                ax.set_title("%s\n%s, %s" % (cond.name, common.pressure_label(cond.confining_kPa),
                                             cond.drainage), fontsize=9)
                # Short labels inside the panel: the title names condition and pressure, and a
                # long label outside squeezed the panels to slivers.
                ax.legend(fontsize=7, loc="best", framealpha=0.8)
            else:
                ax.set_xlabel("axial strain \u03b5\u2090 (%)", fontsize=8.5)
    synthetic = all(c.lab.synthetic for c in conditions)
    reference = "SYNTHETIC reference (twin experiment)" if synthetic else "laboratory"
    if prediction:
        title = ("Prediction: %s curves and the DEM at the calibrated parameters (not fitted to "
                 "these tests)" % reference)
    else:
        title = "Calibration: %s curves and the fitted DEM curves" % reference
    height = fig.get_figheight()
    fig.suptitle(title, fontsize=10, y=1.0 - 0.12 / height, va="top")
    fig.tight_layout()
    if bands > 1:  # tight_layout leaves the suptitle no room above the first band's titles
        fig.subplots_adjust(top=1.0 - 0.9 / height)
    common.add_lab_caption(fig, [c.lab for c in conditions])
    return common.save_figure(fig, out)


PLOTTERS = {"convergence": plot_convergence, "fit": plot_fit}


def plot(cal_dir, out=None, kind="convergence"):
    common.require_dir(cal_dir)
    if kind not in PLOTTERS:
        raise common.InputError("--kind %s: must be one of %s" % (kind, ", ".join(KINDS)))
    out = out or os.path.join(cal_dir, "calibration_%s.png" % kind)
    return PLOTTERS[kind](cal_dir, out)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("calibration", metavar="CAL_DIR",
                        help="output folder of `triaxcal calibrate`")
    parser.add_argument("--kind", choices=KINDS, default="convergence",
                        help="convergence (default) or fit")
    parser.add_argument("--out", help="PNG to write (default: <CAL_DIR>/calibration_<kind>.png)")
    args = parser.parse_args(argv)
    return plot(args.calibration, args.out, args.kind)


if __name__ == "__main__":
    common.cli(main)
