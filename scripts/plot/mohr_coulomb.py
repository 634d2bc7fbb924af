#!/usr/bin/env python3
"""Fig. 7: peak strength against confining pressure with the fitted Mohr-Coulomb line.

    scripts/plot/mohr_coulomb.py RUN_DIR [RUN_DIR ...] [--y sigma1|q] [--envelope total|effective]
                                 [--out PNG]

RUN_DIR is the output folder of a multi-pressure `triaxcal run`: peaks.csv (confining_kPa,
peak_deviator_kPa, sigma1_at_peak_kPa or sigma1_peak_kPa, radial_stress_at_peak_kPa, status) and
mohr_coulomb.json (cohesion_kPa, friction_angle_deg, r_squared; "fitted"; the effective-stress fit
under "effective_stress"). Without peaks.csv the peaks come from each confining_<P>kPa/summary.json.
The line is drawn from mohr_coulomb.json's c and phi,

    sigma1 = N sigma3 + 2 c sqrt(N),  N = (1 + sin phi) / (1 - sin phi),  q = sigma1 - sigma3,

and its legend gives c, phi and R^2 as triaxcal wrote them. Without mohr_coulomb.json (and with at
least two peaks) the script fits sigma1 on sigma3 by least squares itself and says so.
--envelope total (default, the paper's axes): sigma3 = the confining pressure, sigma1 = sigma3 +
q_peak (for undrained runs a total-stress envelope); --envelope effective: sigma3' = the effective
radial stress at the peak (radial_stress_at_peak_kPa), sigma1' = sigma3' + q_peak.
Peaks of runs whose status is not "completed" are drawn hollow. A run set with one confining
pressure gets its peak and a note on the figure and on stderr that no line can be drawn. Several RUN_DIRs (e.g. one per
porosity) get one marker and line style each; points are coloured by confining pressure as in the
other figures. Writes <first RUN_DIR>/mohr_coulomb.png unless --out is given.
"""

import argparse
import math
import sys

import numpy as np
from matplotlib.lines import Line2D

import common

DEFAULT_NAME = "mohr_coulomb.png"
MARKERS = ["o", "s", "^", "D"]


GOOD_STATUS = ("completed", "ok", "")


def _number(value):
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) \
        else math.nan


def peaks_of(run_set, envelope="total"):
    """(confining, sigma3, q_peak, sigma1, completed) arrays, kPa, sorted by confining pressure.

    Rows without a peak (empty cells, null in summary.json) are left out.
    """
    if run_set.peaks is not None:
        t = run_set.peaks
        confining = t.column("confining_kPa")
        q = t.column("peak_deviator_kPa")
        status = t.text("status") if t.has("status") else [""] * len(t)
        if envelope == "effective":
            sigma3 = t.column("radial_stress_at_peak_kPa")
        else:
            sigma3 = confining
    else:
        rows = []
        for run in run_set.runs:
            for key in ["peak_deviator_kPa"] + (["radial_stress_at_peak_kPa"]
                                                if envelope == "effective" else []):
                if key not in run.summary:
                    raise common.InputError("%s/summary.json: missing key '%s' (and no peaks.csv "
                                            "in %s)" % (run.path, key, run_set.path))
            s3 = _number(run.summary.get("radial_stress_at_peak_kPa")) \
                if envelope == "effective" else run.confining_kPa
            rows.append((run.confining_kPa, s3, _number(run.summary["peak_deviator_kPa"]),
                         str(run.summary.get("status", ""))))
        confining = np.array([r[0] for r in rows])
        sigma3 = np.array([r[1] for r in rows])
        q = np.array([r[2] for r in rows])
        status = [r[3] for r in rows]
    completed = np.array([s.strip() in GOOD_STATUS for s in status], dtype=bool)
    # sigma1 = sigma3 + q in both envelopes (peaks.csv's sigma1_at_peak_kPa is confining + q).
    sigma1 = sigma3 + q
    keep = np.isfinite(sigma3) & np.isfinite(q)
    order = np.argsort(confining[keep])
    return tuple(a[keep][order] for a in (confining, sigma3, q, sigma1, completed))


def fit_of(run_set, envelope):
    """(c, phi_deg, r2 or None, origin text) from mohr_coulomb.json, or None with a reason."""
    mc = run_set.mohr_coulomb
    if mc is None:
        return None, None
    if envelope == "effective":
        mc = mc.get("effective_stress")
        if not isinstance(mc, dict):
            raise common.InputError("%s/mohr_coulomb.json: no 'effective_stress' fit"
                                    % run_set.path)
    if mc.get("fitted") is False or mc.get("cohesion_kPa") is None \
            or mc.get("friction_angle_deg") is None:
        if mc.get("fitted") is not False:
            for key in ("cohesion_kPa", "friction_angle_deg"):
                if key not in mc:
                    raise common.InputError("%s/mohr_coulomb.json: missing key '%s'"
                                            % (run_set.path, key))
        return None, "no Mohr-Coulomb fit in mohr_coulomb.json%s" % (
            ": " + str(mc["note"]) if mc.get("note") else "")
    r2 = mc.get("r_squared")
    return (float(mc["cohesion_kPa"]), float(mc["friction_angle_deg"]),
            None if r2 is None else float(r2), "Mohr-Coulomb fit"), None


def fit_here(sigma3, sigma1):
    """Least squares sigma1 = a + N sigma3 -> (c, phi_deg, R^2 of that regression)."""
    n_phi, a = np.polyfit(sigma3, sigma1, 1)
    residual = sigma1 - (a + n_phi * sigma3)
    total = sigma1 - sigma1.mean()
    r2 = 1.0 - float(residual @ residual) / float(total @ total) if total.any() else float("nan")
    if n_phi <= 0:
        raise common.InputError("peaks give a non-positive slope %.3g of sigma1 vs sigma3: "
                                "no Mohr-Coulomb line" % n_phi)
    phi = math.degrees(math.asin((n_phi - 1.0) / (n_phi + 1.0)))
    return a / (2.0 * math.sqrt(n_phi)), phi, r2


def plot(run_paths, out, y="sigma1", envelope="total"):
    if y not in ("sigma1", "q"):
        raise common.InputError("--y %s: must be sigma1 or q" % y)
    if envelope not in ("total", "effective"):
        raise common.InputError("--envelope %s: must be total or effective" % envelope)
    run_sets = [common.load_run_set(p) for p in run_paths]
    fig, axes = common.new_figure()
    ax = axes[0][0]
    handles = []
    notes = []
    x_max = 0.0
    any_incomplete = False
    for k, run_set in enumerate(run_sets):
        confining, sigma3, q, sigma1, completed = peaks_of(run_set, envelope)
        if not len(sigma3):
            notes.append("%s: no peaks" % run_set.name)
            continue
        values = sigma1 if y == "sigma1" else q
        marker = MARKERS[k % len(MARKERS)]
        name = "DEM peaks" if len(run_sets) == 1 else "DEM peaks, %s" % run_set.name
        desc = run_set.description()
        for p, s3, v, done in zip(confining, sigma3, values, completed):
            colour = common.pressure_colour(p)
            ax.plot([s3], [v], marker=marker, markersize=8, linestyle="none", zorder=3,
                    color=colour, markeredgecolor="black" if done else colour,
                    markerfacecolor=colour if done else "none", markeredgewidth=1.0 if done
                    else 1.8)
            any_incomplete = any_incomplete or not done
        handles.append(Line2D([], [], marker=marker, linestyle="none", color="0.6",
                              markeredgecolor="black", markersize=8,
                              label=name + (" (%s)" % desc if desc else "")))
        x_max = max(x_max, float(sigma3.max()))
        fit, why_not = fit_of(run_set, envelope)
        pressures = sorted(set(float(p) for p in confining))
        if fit is None and len(pressures) < 2:
            # One point fixes no line; without this the figure shows a lone marker unexplained.
            why_not = "%sonly one confining pressure (%s kPa): a Mohr-Coulomb line needs peaks " \
                      "at two or more" % ("" if len(run_sets) == 1 else run_set.name + ": ",
                                          common.fmt_num(pressures[0]))
            print("mohr_coulomb.py: note: %s" % why_not, file=sys.stderr)
        if fit is None and why_not is None and len(sigma3) >= 2:
            c, phi, r2 = fit_here(sigma3[completed], sigma1[completed]) if completed.sum() >= 2 \
                else fit_here(sigma3, sigma1)
            fit = (c, phi, r2, "Mohr-Coulomb, fitted by this script (no mohr_coulomb.json)")
        if fit is None:
            if why_not:
                notes.append(why_not)
            continue
        c, phi, r2, origin = fit
        s = math.sin(math.radians(phi))
        n_phi = (1.0 + s) / (1.0 - s)
        xs = np.linspace(0.0, 1.15 * float(sigma3.max()), 50)
        line = n_phi * xs + 2.0 * c * math.sqrt(n_phi)
        if y == "q":
            line = line - xs
        r2_text = ", R\u00b2 = %s" % common.fmt_num(r2, 5) if r2 is not None else ""
        h, = ax.plot(xs, line, common.LINESTYLES[k % len(common.LINESTYLES)], color="black",
                     linewidth=1.2, zorder=2,
                     label="%s%s: c = %s kPa, \u03c6 = %s\u00b0%s" % (
                         origin, "" if len(run_sets) == 1 else " (%s)" % run_set.name,
                         common.fmt_num(c), common.fmt_num(phi), r2_text))
        handles.append(h)
    if any_incomplete:
        handles.append(Line2D([], [], marker="o", linestyle="none", markerfacecolor="none",
                              markeredgecolor="0.4", markersize=8,
                              label="run not completed (status in peaks.csv)"))
    if x_max == 0.0:
        raise common.InputError("%s: no peak to plot" % ", ".join(run_paths))
    ax.set_xlim(0.0, 1.15 * x_max)
    ax.set_ylim(bottom=0.0)
    if envelope == "total":
        ax.set_xlabel("confining pressure \u03c3\u2083 (kPa)")
        ax.set_ylabel("peak \u03c3\u2081 = \u03c3\u2083 + q (kPa)" if y == "sigma1"
                      else "peak deviator stress q (kPa)")
    else:
        ax.set_xlabel("effective radial stress at the peak \u03c3\u2083' (kPa)")
        ax.set_ylabel("peak \u03c3\u2081' = \u03c3\u2083' + q (kPa)" if y == "sigma1"
                      else "peak deviator stress q (kPa)")
    ax.set_title("Peak strength vs confining pressure (%s stress)" % envelope, fontsize=11)
    ax.grid(True, color="0.9", linewidth=0.6)
    ax.legend(handles=handles, fontsize=7.5, loc="upper left", framealpha=0.85)
    if notes:
        ax.text(0.98, 0.03, "\n".join(notes), transform=ax.transAxes, ha="right", va="bottom",
                fontsize=8, color="#a04000")

    fig.tight_layout()
    return common.save_figure(fig, out)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR",
                        help="output folder of a multi-pressure `triaxcal run`")
    parser.add_argument("--y", choices=("sigma1", "q"), default="sigma1",
                        help="plot peak sigma1 (default) or peak q against sigma3")
    parser.add_argument("--envelope", choices=("total", "effective"), default="total",
                        help="sigma3 = confining pressure (default) or the effective radial "
                             "stress at the peak")
    parser.add_argument("--out", help="PNG to write (default: <first RUN_DIR>/%s)" % DEFAULT_NAME)
    args = parser.parse_args(argv)
    out = args.out or common.default_out(args.runs[0], DEFAULT_NAME)
    return plot(args.runs, out, args.y, args.envelope)


if __name__ == "__main__":
    common.cli(main)
