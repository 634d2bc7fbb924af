#!/usr/bin/env python3
"""What the spheres still cannot do: per lab test, the errors a fit or a prediction leaves, and
where the model form (rigid, unbreakable spheres with a contact law) fails, with the evidence.

    scripts/model_limits.py RESULT_DIR [RESULT_DIR ...] [--out FILE.md]

Each RESULT_DIR is the --out folder of `triaxcal calibrate` (fit_table.csv) or of
`triaxcal predict` (prediction_table.csv) on lab tests; each condition's fit/<name>/comparison.csv
(lab and simulated curves on one strain grid) gives the curve measures. Several folders (a fit and
the prediction made from it) give one table, each row saying which it came from. Writes FILE.md
(default: model_limits.md in the first folder) and, beside it, the same rows as a CSV.

Per condition (a lab test):
  peak_error_pct, modulus_error_pct     from the fit or prediction table (simulated vs lab)
  ref/sim_axial_strain_at_peak_pct      where each curve peaks (at its end: still hardening)
  ref/sim_volumetric_strain_at_10pct    drained tests, % (compression positive), interpolated at
                                        10 % axial strain; and their difference
  ref/sim_q_end_over_peak               the deviator at the curves' common end over its peak:
                                        1 = no softening
  ref/sim_excess_pore_pressure_end_kPa  undrained tests, at the common end, over the confining
                                        pressure (ru)
Model-form findings, each with the numbers that decide it (thresholds below):
  static liquefaction   undrained lab curve falls to < 50 % of its peak with ru > 0.7, the
                        simulation keeps > 80 % of its peak
  not run               the model could not run the test (its status and reason: a density the
                        preparation cannot reach, say)
  no softening          lab softens (q_end/peak < 0.9), the simulation does not (> 0.97)
  excess softening      the simulation softens (q_end/peak < 0.9), the lab does not (> 0.97)
  too little contraction  drained, the lab contracts and the simulation's volumetric strain at
                        10 % axial is > 1 % (of strain) below the lab's
  too dilatant          the lab dilates and the simulation dilates > 1 % more
  too contractive       the lab contracts and the simulation contracts > 1 % more
  too little dilation   the lab dilates and the simulation is > 1 % more compressive
  pressure-dependent stiffness  per drainage, E50 = A sigma3^n exp(c e0) fitted to the lab's and
                        to the simulated moduli; the ratio E50(highest) / E50(lowest pressure)
                        that n implies, lab against simulation: more than 25 % apart
The thresholds are judgement, not physics: they separate a model-form failure from a calibration
miss at the scale of the lab data's own scatter.
"""

import argparse
import csv
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "plot"))

import common  # noqa: E402
import numpy as np  # noqa: E402

LIQUEFIED_Q_FRACTION = 0.5
LIQUEFIED_RU = 0.7
SIM_KEEPS_Q_FRACTION = 0.8
SOFTENS = 0.9
NO_SOFTENING = 0.97
VOLUMETRIC_GAP_PCT = 1.0
STIFFNESS_TREND_GAP = 0.25
VOLUMETRIC_AT_PCT = 10.0

COLUMNS = [
    "source", "condition", "drainage", "confining_kPa", "void_ratio_initial",
    "porosity_target", "porosity_consolidated", "peak_error_pct",
    "ref_axial_strain_at_peak_pct", "sim_axial_strain_at_peak_pct", "modulus_error_pct",
    "ref_volumetric_strain_at_10pct", "sim_volumetric_strain_at_10pct",
    "volumetric_error_at_10pct", "ref_q_end_over_peak", "sim_q_end_over_peak",
    "ref_excess_pore_pressure_end_kPa", "sim_excess_pore_pressure_end_kPa", "findings",
]


def number(text):
    try:
        value = float(text)
    except (TypeError, ValueError):
        return math.nan
    return value


def interpolate(x, y, at):
    points = [(a, b) for a, b in zip(x, y) if math.isfinite(a) and math.isfinite(b)]
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        if x0 <= at <= x1 and x1 > x0:
            return y0 + (y1 - y0) * (at - x0) / (x1 - x0)
    return math.nan


def end_over_peak(values):
    finite = [v for v in values if math.isfinite(v)]
    if not finite or max(finite) <= 0:
        return math.nan
    return finite[-1] / max(finite)


def curve_measures(folder, condition, drainage, confining):
    """The measures read from fit/<condition>/comparison.csv; NaN where it is missing."""
    path = os.path.join(folder, "fit", condition, "comparison.csv")
    measures = {k: math.nan for k in (
        "ref_volumetric_strain_at_10pct", "sim_volumetric_strain_at_10pct",
        "ref_q_end_over_peak", "sim_q_end_over_peak",
        "ref_excess_pore_pressure_end_kPa", "sim_excess_pore_pressure_end_kPa")}
    if not os.path.isfile(path):
        return measures, False
    table = common.read_table(path, required=("axial_strain_pct", "ref_deviator_kPa",
                                              "sim_deviator_kPa"))
    rows = table.row_dicts()
    strain = [number(r["axial_strain_pct"]) for r in rows]
    for side in ("ref", "sim"):
        measures[side + "_q_end_over_peak"] = end_over_peak(
            [number(r[side + "_deviator_kPa"]) for r in rows])
        volumetric = side + "_volumetric_strain_pct"
        if drainage == "drained" and volumetric in table.columns:
            measures[side + "_volumetric_strain_at_10pct"] = interpolate(
                strain, [number(r[volumetric]) for r in rows], VOLUMETRIC_AT_PCT)
        pore = side + "_excess_pore_pressure_kPa"
        if drainage == "undrained" and pore in table.columns:
            values = [number(r[pore]) for r in rows if math.isfinite(number(r[pore]))]
            if values:
                measures[side + "_excess_pore_pressure_end_kPa"] = values[-1]
    return measures, True


def lab_void_ratio(folder, condition):
    """The lab test's initial void ratio, through conditions.csv's lab_metadata path."""
    path = os.path.join(folder, "conditions.csv")
    if not os.path.isfile(path):
        return math.nan
    for row in common.read_table(path, required=("condition",)).row_dicts():
        if row["condition"] == condition and row.get("lab_metadata"):
            meta = common.resolve_path(row["lab_metadata"], folder)
            if os.path.isfile(meta):
                value = common.read_json(meta).get("void_ratio_initial")
                return float(value) if value is not None else math.nan
    return math.nan


def load_rows(folder):
    if os.path.isfile(os.path.join(folder, "prediction_table.csv")):
        table_name, source = "prediction_table.csv", "predicted"
    elif os.path.isfile(os.path.join(folder, "fit_table.csv")):
        table_name, source = "fit_table.csv", "fitted"
    else:
        raise common.InputError(
            "%s: neither fit_table.csv (triaxcal calibrate) nor prediction_table.csv "
            "(triaxcal predict)" % folder)
    table = common.read_table(os.path.join(folder, table_name), required=(
        "condition", "reference", "drainage", "confining_kPa", "peak_error_pct",
        "ref_axial_strain_at_peak_pct", "sim_axial_strain_at_peak_pct", "modulus_error_pct",
        "ref_modulus_MPa", "sim_modulus_MPa"))
    rows = []
    curves_missing = 0
    for r in table.row_dicts():
        if r["reference"] != "lab":
            raise common.InputError("%s: condition %s is %s, not a lab test: model limits are "
                                    "measured on lab data only" % (folder, r["condition"],
                                                                   r["reference"]))
        confining = number(r["confining_kPa"])
        measures, found = curve_measures(folder, r["condition"], r["drainage"], confining)
        curves_missing += 0 if found else 1
        row = {
            "source": source + " (" + os.path.basename(os.path.normpath(folder)) + ")",
            "condition": r["condition"], "drainage": r["drainage"], "confining_kPa": confining,
            "void_ratio_initial": lab_void_ratio(folder, r["condition"]),
            "porosity_target": number(r.get("porosity_target")),
            "porosity_consolidated": number(r.get("porosity_consolidated")),
            "peak_error_pct": number(r["peak_error_pct"]),
            "ref_axial_strain_at_peak_pct": number(r["ref_axial_strain_at_peak_pct"]),
            "sim_axial_strain_at_peak_pct": number(r["sim_axial_strain_at_peak_pct"]),
            "modulus_error_pct": number(r["modulus_error_pct"]),
            "ref_modulus_MPa": number(r["ref_modulus_MPa"]),
            "sim_modulus_MPa": number(r["sim_modulus_MPa"]),
        }
        row.update(measures)
        row["volumetric_error_at_10pct"] = (row["sim_volumetric_strain_at_10pct"]
                                            - row["ref_volumetric_strain_at_10pct"])
        status = r.get("status", "completed")
        if status != "completed":
            # A test the model could not even run is a finding of its own: say why.
            reason = (r.get("failure") or status).split(": ", 1)[-1].split(" (")[0]
            row["findings"] = "not run (%s): %s" % (status, reason)
        else:
            row["findings"] = condition_findings(row)
        rows.append(row)
    return rows, curves_missing


def condition_findings(row):
    found = []
    ref_q, sim_q = row["ref_q_end_over_peak"], row["sim_q_end_over_peak"]
    if row["drainage"] == "undrained":
        ru = row["ref_excess_pore_pressure_end_kPa"] / row["confining_kPa"]
        if ref_q < LIQUEFIED_Q_FRACTION and ru > LIQUEFIED_RU and sim_q > SIM_KEEPS_Q_FRACTION:
            found.append("static liquefaction: lab q_end/peak %.2f with ru %.2f, simulation "
                         "keeps %.2f" % (ref_q, ru, sim_q))
    if ref_q < SOFTENS and sim_q > NO_SOFTENING and not found:
        found.append("no softening: lab q_end/peak %.2f, simulation %.2f" % (ref_q, sim_q))
    if sim_q < SOFTENS and ref_q > NO_SOFTENING:
        found.append("excess softening: simulation q_end/peak %.2f, lab %.2f" % (sim_q, ref_q))
    # Compression positive: a negative gap is the simulation less contractive (more dilatant)
    # than the lab, a positive one more contractive (less dilatant).
    gap = row["volumetric_error_at_10pct"]
    lab_dilates = row["ref_volumetric_strain_at_10pct"] < 0
    if math.isfinite(gap) and gap < -VOLUMETRIC_GAP_PCT:
        found.append("%s: %.2f %% less volumetric strain than the lab at 10 %% axial" % (
            "too dilatant" if lab_dilates else "too little contraction", -gap))
    if math.isfinite(gap) and gap > VOLUMETRIC_GAP_PCT:
        found.append("%s: %.2f %% more volumetric strain than the lab at 10 %% axial" % (
            "too little dilation" if lab_dilates else "too contractive", gap))
    return "; ".join(found)


def exponent_standard_error(design, target, coefficients):
    """The standard error of the pressure exponent n (column 1 of the design) of a least-squares
    fit: sqrt(s^2 [(X^T X)^-1]_11) with s^2 = RSS / (tests - 3); nan with no residual degree of
    freedom."""
    freedom = design.shape[0] - design.shape[1]
    if freedom <= 0:
        return float("nan")
    residual = target - design @ coefficients
    variance = float(residual @ residual) / freedom
    return math.sqrt(variance * float(np.linalg.inv(design.T @ design)[1, 1]))


def stiffness_trends(rows):
    """Per drainage: log E50 = a + n log(sigma3) + c e0 fitted by least squares to the lab's and
    to the simulation's moduli (the void ratio as a covariate, because a lab series' void ratio
    falls as its pressure rises), and the ratio E50(high) / E50(low) the exponent n implies over
    the set's pressure range, lab against simulation."""
    trends = []
    for drainage in sorted({r["drainage"] for r in rows}):
        chosen = [r for r in rows if r["drainage"] == drainage
                  and all(math.isfinite(r[k]) and r[k] > 0 for k in (
                      "confining_kPa", "ref_modulus_MPa", "sim_modulus_MPa"))
                  and math.isfinite(r["void_ratio_initial"])]
        pressures = sorted({round(r["confining_kPa"], -1) for r in chosen})
        if len(chosen) < 4 or len(pressures) < 2:
            continue
        design = np.array([[1.0, math.log(r["confining_kPa"]), r["void_ratio_initial"]]
                           for r in chosen])
        low, high = min(r["confining_kPa"] for r in chosen), max(r["confining_kPa"] for r in chosen)
        exponents, errors = {}, {}
        for side in ("ref", "sim"):
            target = np.array([math.log(r[side + "_modulus_MPa"]) for r in chosen])
            coefficients = np.linalg.lstsq(design, target, rcond=None)[0]
            exponents[side] = float(coefficients[1])
            errors[side] = exponent_standard_error(design, target, coefficients)
        ref_ratio = (high / low) ** exponents["ref"]
        sim_ratio = (high / low) ** exponents["sim"]
        trends.append({
            "drainage": drainage, "tests": len(chosen),
            "pressures_kPa": "%s / %s" % (fmt(low), fmt(high)),
            "ref_exponent": exponents["ref"], "sim_exponent": exponents["sim"],
            "ref_exponent_se": errors["ref"], "sim_exponent_se": errors["sim"],
            "ref_ratio": ref_ratio, "sim_ratio": sim_ratio,
            # The ratios n +- one standard error imply: how far the scatter of single specimens
            # and packings alone moves the ratio.
            "sim_ratio_range": ((high / low) ** (exponents["sim"] - errors["sim"]),
                                (high / low) ** (exponents["sim"] + errors["sim"])),
            "fails": abs(sim_ratio / ref_ratio - 1.0) > STIFFNESS_TREND_GAP,
        })
    return trends


def fmt(value, digits=3):
    if isinstance(value, str):
        return value
    return "" if value is None or not math.isfinite(value) else common.fmt_num(value, digits)


def fixed(value, decimals=3):
    """A standard error with a fixed number of decimals (an exact fit's 1e-17 reads 0.000)."""
    return "" if value is None or not math.isfinite(value) else "%.*f" % (decimals, value)


def median(values):
    values = sorted(v for v in values if math.isfinite(v))
    if not values:
        return math.nan
    mid = len(values) // 2
    return values[mid] if len(values) % 2 else 0.5 * (values[mid - 1] + values[mid])


def write_markdown(path, rows, trends, folders, curves_missing):
    lines = ["# What the spheres still cannot do", "",
             "Made by `scripts/model_limits.py` from: " + ", ".join(
                 "`%s`" % os.path.basename(os.path.normpath(f)) for f in folders) + ".", ""]
    for source in sorted({r["source"] for r in rows}):
        chosen = [r for r in rows if r["source"] == source]
        peaks = [abs(r["peak_error_pct"]) for r in chosen]
        lines.append("- %s: %d tests, median |peak error| %s %%, largest %s %%; median "
                     "|E50 error| %s %%." % (source, len(chosen), fmt(median(peaks)),
                                             fmt(max(peaks)), fmt(median(
                                                 [abs(r["modulus_error_pct"]) for r in chosen]))))
    if curves_missing:
        lines.append("- %d conditions have no fit/<name>/comparison.csv: their curve measures "
                     "are empty." % curves_missing)
    lines += ["", "## Per test", "",
              "| source | test | drainage | sigma3 (kPa) | e0 | n target / reached | peak err (%) "
              "| strain at peak lab / sim (%) | E50 err (%) | eps_v at 10 % lab / sim (%) "
              "| q_end/peak lab / sim | u_end lab / sim (kPa) | model-form findings |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| " + " | ".join([
            r["source"], r["condition"], r["drainage"], fmt(r["confining_kPa"]),
            fmt(r["void_ratio_initial"]),
            fmt(r["porosity_target"], 4) + " / " + fmt(r["porosity_consolidated"], 4),
            fmt(r["peak_error_pct"]),
            fmt(r["ref_axial_strain_at_peak_pct"]) + " / " + fmt(r["sim_axial_strain_at_peak_pct"]),
            fmt(r["modulus_error_pct"]),
            fmt(r["ref_volumetric_strain_at_10pct"]) + " / "
            + fmt(r["sim_volumetric_strain_at_10pct"]),
            fmt(r["ref_q_end_over_peak"]) + " / " + fmt(r["sim_q_end_over_peak"]),
            fmt(r["ref_excess_pore_pressure_end_kPa"]) + " / "
            + fmt(r["sim_excess_pore_pressure_end_kPa"]),
            r["findings"] or "-"]) + " |")
    lines += ["", "## Stiffness against pressure", "",
              "E50 = A sigma3^n exp(c e0), fitted by least squares to the lab's and to the "
              "simulated moduli of each drainage (the void ratio as a covariate: a lab series' "
              "void ratio falls as its pressure rises); the ratio is E50 at the highest over "
              "E50 at the lowest pressure that n implies. More than %d %% apart: the contact "
              "law's pressure dependence is not the soil's." % round(100 * STIFFNESS_TREND_GAP),
              "", "The standard errors of n are the regression's (its residuals: one specimen's "
              "or one packing's scatter about the trend); the range is the simulated ratio at n "
              "+- one standard error.",
              "", "| drainage | tests | sigma3 low / high (kPa) | n lab | n simulated "
              "| ratio lab | ratio simulated | pressure-dependent stiffness "
              "| n lab SE | n simulated SE | ratio simulated at n +- SE |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in trends:
        lines.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s - %s |" % (
            t["drainage"], t["tests"], t["pressures_kPa"], fmt(t["ref_exponent"]),
            fmt(t["sim_exponent"]), fmt(t["ref_ratio"]), fmt(t["sim_ratio"]),
            "fails" if t["fails"] else "holds", fixed(t["ref_exponent_se"]),
            fixed(t["sim_exponent_se"]), fmt(t["sim_ratio_range"][0]),
            fmt(t["sim_ratio_range"][1])))
    counts = {}
    for r in rows:
        for finding in filter(None, r["findings"].split("; ")):
            key = finding.split(":")[0]
            counts[key] = counts.get(key, 0) + 1
    lines += ["", "## Summary", ""]
    for key in sorted(counts):
        lines.append("- %s: %d of %d tests" % (key, counts[key], len(rows)))
    for t in trends:
        lines.append("- pressure-dependent stiffness (%s): E50 rises %s times over the pressure "
                     "range in the lab, %s times in the simulation: %s" % (
                         t["drainage"], fmt(t["ref_ratio"]), fmt(t["sim_ratio"]),
                         "fails" if t["fails"] else "holds"))
    text = "\n".join(lines) + "\n"
    with open(path + ".tmp", "w") as f:
        f.write(text)
    os.replace(path + ".tmp", path)


def write_csv(path, rows):
    with open(path + ".tmp", "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(COLUMNS)
        for r in rows:
            writer.writerow([r[c] if isinstance(r[c], str) else fmt(r[c], 6) for c in COLUMNS])
    os.replace(path + ".tmp", path)


def main(argv):
    parser = argparse.ArgumentParser(prog="model_limits.py", description=__doc__.split("\n")[0])
    parser.add_argument("folders", nargs="+", help="calibrate or predict --out folders")
    parser.add_argument("--out", help="the markdown file (default RESULT_DIR/model_limits.md)")
    args = parser.parse_args(argv)
    rows, missing = [], 0
    for folder in args.folders:
        common.require_dir(folder)
        folder_rows, folder_missing = load_rows(folder)
        rows += folder_rows
        missing += folder_missing
    out = args.out or os.path.join(args.folders[0], "model_limits.md")
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    write_markdown(out, rows, stiffness_trends(rows), args.folders, missing)
    write_csv(os.path.splitext(out)[0] + ".csv", rows)
    return out


if __name__ == "__main__":
    common.cli(main)
