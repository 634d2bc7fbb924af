#!/usr/bin/env python3
"""scripts/model_limits.py on hand-made fit and prediction folders whose answers are known.

The folders are written here, not simulated: each curve is chosen so that one finding must be
made (or must not), and the moduli follow E50 = sigma3^n exactly so that the fitted exponents are
known to rounding. Exit 0 when every check holds; the first failed check exits 1 naming it.
"""

import csv
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "model_limits.py")
TABLE_COLUMNS = [
    "condition", "reference", "drainage", "confining_kPa", "status", "porosity_target",
    "porosity_consolidated", "ref_peak_deviator_kPa", "sim_peak_deviator_kPa", "peak_error_pct",
    "ref_axial_strain_at_peak_pct", "sim_axial_strain_at_peak_pct", "modulus", "ref_modulus_MPa",
    "sim_modulus_MPa", "modulus_error_pct", "deviator_rmse_kPa", "deviator_nrmse",
    "volumetric_strain_rmse_pct", "pore_pressure_rmse_kPa", "condition_objective",
    "objective_share_pct", "failure",
]


def check(condition, what):
    if not condition:
        print("FAILED: " + what)
        sys.exit(1)


def write_csv(path, header, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)


def make_folder(root, name, table, tests):
    """tests: (condition, drainage, sigma3, e0, lab E50, sim E50, curve rows, curve header)."""
    folder = os.path.join(root, name)
    lab = os.path.join(root, "lab")
    os.makedirs(lab, exist_ok=True)
    rows, conditions = [], []
    for condition, drainage, sigma3, e0, ref_e, sim_e, curve, header in tests:
        with open(os.path.join(lab, condition + ".json"), "w") as f:
            json.dump({"void_ratio_initial": e0}, f)
        conditions.append([condition, "../lab/%s.json" % condition, sigma3, drainage])
        row = {c: "" for c in TABLE_COLUMNS}
        row.update(condition=condition, reference="lab", drainage=drainage, confining_kPa=sigma3,
                   status="completed", porosity_target=0.4, porosity_consolidated=0.4001,
                   peak_error_pct=-10, ref_axial_strain_at_peak_pct=5,
                   sim_axial_strain_at_peak_pct=6, modulus="E50", ref_modulus_MPa=ref_e,
                   sim_modulus_MPa=sim_e, modulus_error_pct=100 * (sim_e / ref_e - 1))
        rows.append([row[c] for c in TABLE_COLUMNS])
        write_csv(os.path.join(folder, "fit", condition, "comparison.csv"), header, curve)
    write_csv(os.path.join(folder, table), TABLE_COLUMNS, rows)
    write_csv(os.path.join(folder, "conditions.csv"),
              ["condition", "lab_metadata", "confining_kPa", "drainage"], conditions)
    return folder


DRAINED = ["axial_strain_pct", "ref_deviator_kPa", "sim_deviator_kPa",
           "ref_volumetric_strain_pct", "sim_volumetric_strain_pct"]
UNDRAINED = ["axial_strain_pct", "ref_deviator_kPa", "sim_deviator_kPa",
             "ref_excess_pore_pressure_kPa", "sim_excess_pore_pressure_kPa"]


def drained_curve(ref_volumetric_at_10, sim_volumetric_at_10, ref_end, sim_end):
    # Peak 100 at 5 %, then straight to the end fraction at 15 %; volumetric strain linear.
    rows = []
    for strain in (0, 5, 10, 15):
        ref_q = 20 * strain if strain <= 5 else 100 + (ref_end - 1) * 100 * (strain - 5) / 10
        sim_q = 20 * strain if strain <= 5 else 100 + (sim_end - 1) * 100 * (strain - 5) / 10
        rows.append([strain, ref_q, sim_q, ref_volumetric_at_10 * strain / 10,
                     sim_volumetric_at_10 * strain / 10])
    return rows


def main():
    with tempfile.TemporaryDirectory() as root:
        # Fitted: drained tests with E50 = sigma3^0.5 (lab) and sigma3^0.25 (simulation) times a
        # void-ratio factor, so that n lab = 0.5 and n simulated = 0.25 exactly.
        fitted = []
        for i, (sigma3, e0) in enumerate([(50, 0.9), (400, 0.85), (50, 0.75), (400, 0.7),
                                          (200, 0.72)]):
            factor = 2.0 ** (-e0)
            if i == 0:
                curve = drained_curve(2.0, 0.5, 1.0, 1.0)  # the spheres contract too little
            elif i == 4:
                curve = drained_curve(-3.0, -0.5, 0.8, 0.8)  # the lab dilates, they barely do
            else:
                curve = drained_curve(-1.0, -1.2, 0.8, 0.99 if i == 1 else 0.8)
            fitted.append(("T%d" % i, "drained", sigma3, e0, factor * sigma3 ** 0.5,
                           factor * sigma3 ** 0.25, curve, DRAINED))
        fit_dir = make_folder(root, "fit", "fit_table.csv", fitted)
        # Predicted: an undrained test that liquefies in the lab and not in the simulation.
        liquefying = [[0, 0, 0, 0, 0], [1, 100, 80, 50, 40], [5, 40, 100, 170, 60],
                      [15, 20, 95, 180, 70]]
        predict_dir = make_folder(root, "predict", "prediction_table.csv", [
            ("U1", "undrained", 200, 0.8, 10, 12, liquefying, UNDRAINED)])
        out = os.path.join(root, "report", "limits.md")
        done = subprocess.run([sys.executable, SCRIPT, fit_dir, predict_dir, "--out", out],
                              capture_output=True, text=True)
        check(done.returncode == 0, "exit 0 on a fit and a prediction folder: " + done.stderr)
        text = open(out).read()
        rows = list(csv.DictReader(open(os.path.splitext(out)[0] + ".csv")))
        check(len(rows) == 6, "one row per lab test (6), got %d" % len(rows))
        by_name = {r["condition"]: r for r in rows}
        check(by_name["T0"]["source"].startswith("fitted")
              and by_name["U1"]["source"].startswith("predicted"),
              "each row says whether it was fitted or predicted")
        check(abs(float(by_name["T0"]["ref_volumetric_strain_at_10pct"]) - 2.0) < 1e-9
              and abs(float(by_name["T0"]["volumetric_error_at_10pct"]) + 1.5) < 1e-9,
              "volumetric strain at 10 %% axial and its error read from the curves")
        check("too little contraction: 1.50 %" in by_name["T0"]["findings"],
              "a 1.5 %% contraction gap is found: " + by_name["T0"]["findings"])
        check("too little dilation: 2.50 %" in by_name["T4"]["findings"],
              "a lab that dilates 3 %% against 0.5 %% is too little dilation: "
              + by_name["T4"]["findings"])
        check(by_name["T2"]["findings"] == "" and by_name["T3"]["findings"] == "",
              "equal softening and a 0.2 %% volumetric gap give no finding")
        check("no softening: lab q_end/peak 0.80, simulation 0.99" in by_name["T1"]["findings"],
              "a lab that softens to 0.8 against 0.99 is found: " + by_name["T1"]["findings"])
        check("static liquefaction" in by_name["U1"]["findings"],
              "a lab curve at 0.2 of its peak with ru 0.9 is static liquefaction: "
              + by_name["U1"]["findings"])
        check("| drained | 5 | 50 / 400 | 0.5 | 0.25 | 2.83 | 1.68 | fails |" in text,
              "the stiffness exponents 0.5 and 0.25 are recovered, ratios 8^n")
        check("median |peak error| 10 %" in text, "the per-source medians are given")
        check("| fails | 0.000 | 0.000 | 1.68 - 1.68 |" in text,
              "an exact trend has standard errors 0 and a ratio range of one value")
        # Scatter about the trend: the simulated log E50 moved by d, orthogonal to the design's
        # columns (1, ln sigma3, e0), leaves n = 0.25 and gives the standard error
        # sqrt(|d|^2 / (5 - 3) [(X^T X)^-1]_11) and the ratio range 8^(0.25 +- SE).
        design = np.array([[1.0, math.log(t[2]), t[3]] for t in fitted])
        d = np.array([0.1, -0.2, 0.05, 0.3, -0.1])
        d -= design @ np.linalg.lstsq(design, d, rcond=None)[0]
        se = math.sqrt(float(d @ d) / 2 * float(np.linalg.inv(design.T @ design)[1, 1]))
        scattered = [t[:5] + (t[5] * math.exp(d[i]),) + t[6:] for i, t in enumerate(fitted)]
        scatter_out = os.path.join(root, "report", "scatter.md")
        done = subprocess.run([sys.executable, SCRIPT, make_folder(root, "scatter", "fit_table.csv",
                                                                    scattered),
                               "--out", scatter_out], capture_output=True, text=True)
        check(done.returncode == 0, "exit 0 on the scattered fit: " + done.stderr)
        scatter_text = open(scatter_out).read()
        expected = "| 0.25 | 2.83 | 1.68 | fails | 0.000 | %.3f | %.3g - %.3g |" % (
            se, 8 ** (0.25 - se), 8 ** (0.25 + se))
        check(se > 0.05 and expected in scatter_text,
              "the exponent's standard error %.3g and its ratio range are given: %s" % (
                  se, expected))
        # Bad input: a folder that is neither, and a synthetic reference.
        empty = os.path.join(root, "empty")
        os.makedirs(empty)
        done = subprocess.run([sys.executable, SCRIPT, empty], capture_output=True, text=True)
        check(done.returncode == 2 and "fit_table.csv" in done.stderr,
              "exit 2 naming the missing table on a folder that is not a result")
        synthetic = make_folder(root, "twin", "fit_table.csv", fitted[:1])
        table = os.path.join(synthetic, "fit_table.csv")
        with open(table) as f:
            body = f.read().replace(",lab,", ",synthetic,")
        with open(table, "w") as f:
            f.write(body)
        done = subprocess.run([sys.executable, SCRIPT, synthetic], capture_output=True, text=True)
        check(done.returncode == 2 and "not a lab test" in done.stderr,
              "exit 2 on a synthetic reference: limits are measured on lab data only")
    print("model_limits.py: all checks passed")


if __name__ == "__main__":
    main()
