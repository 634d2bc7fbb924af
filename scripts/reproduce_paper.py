#!/usr/bin/env python3
"""The paper reproduced: every stated result beside triaxcal's, from one batch.

    scripts/reproduce_paper.py BATCH_DIR [--out DIR] [--twin CALIBRATION_DIR]

BATCH_DIR is the output of `triaxcal batch experiments/paper/reproduce.json --out BATCH_DIR` (or
of any batch of run jobs with the paper's Table 2 contacts; jobs are told apart by their
resolved.json, not their names). Writes into DIR (default BATCH_DIR):

  paper_comparison.md   one row per result the paper states: the paper's statement or number,
                        ours, agree / partly / disagree / not testable, the rule that decided it,
                        the evidence, and for every disagreement the reason
  matrix.csv            one row per run: drainage, nominal and consolidated porosity, pressure,
                        peak, strain at peak, E50, volumetric strain, pore pressure, coordination
  field_measures.csv    the velocity-field and force-chain measures (scripts/plot/paper_fields.py);
                        read back from DIR when the runs' fields/ snapshots are gone
  figures/*.png         the analogues of the paper's Figures 3, 6, 7, 8, 10, 11 and 12

The Table 2 twin (a calibration of triaxcal against its own synthetic curves) is read from the
batch's calibration job, or from --twin.
"""

import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "plot"))

import common  # noqa: E402
import paper_batch  # noqa: E402
import paper_checks as checks  # noqa: E402
import paper_fields  # noqa: E402
import paper_figures  # noqa: E402

MATRIX_COLUMNS = [
    ("job", None), ("drainage", None), ("bond_tensile_N", None),
    ("porosity_nominal", None), ("confining_kPa", None),
    ("porosity_consolidated", "porosity_consolidated"), ("particles", "particles"),
    ("peak_deviator_kPa", "peak_deviator_kPa"),
    ("axial_strain_at_peak_pct", "axial_strain_at_peak_pct"), ("E50_MPa", "E50_MPa"),
    ("residual_deviator_kPa", "residual_deviator_kPa"),
    ("max_contraction_pct", "max_contraction_pct"),
    ("final_volumetric_strain_pct", "final_volumetric_strain_pct"),
    ("peak_excess_pore_pressure_kPa", "peak_excess_pore_pressure_kPa"),
    ("coordination_initial", "coordination_initial"), ("coordination_max", "coordination_max"),
    ("coordination_final", "coordination_final"), ("wall_time_s", "wall_time_s"),
]


def write_matrix(batch, path):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([c for c, _ in MATRIX_COLUMNS])
        for r in sorted(batch.runs, key=lambda r: (r.bonded, r.drainage, r.porosity,
                                                    r.confining_kPa)):
            fixed = {"job": r.job, "drainage": r.drainage, "bond_tensile_N": r.bond_N,
                     "porosity_nominal": r.porosity, "confining_kPa": r.confining_kPa}
            w.writerow([common.fmt_num(fixed[c], 6) if key is None else
                        common.fmt_num(r.metric(key), 6) if r.metric(key) is not None else ""
                        for c, key in MATRIX_COLUMNS])
    os.replace(tmp, path)


def field_rows(batch, out_dir):
    rows = []
    for r in batch.select("drained"):
        rows += paper_fields.run_field_measures(r)
    path = os.path.join(out_dir, "field_measures.csv")
    if rows:
        paper_fields.write_field_measures(rows, path)
        return rows, "computed from the runs' fields/ snapshots"
    if os.path.isfile(path):
        return paper_fields.read_field_measures(path), "read from field_measures.csv"
    return [], "no field snapshots"


def all_rows(batch, fields, twin):
    drained = checks.shapes(batch, "drained")
    undrained = checks.shapes(batch, "undrained")
    bonded, unbonded = {}, {}
    for drainage in ("drained", "undrained"):
        for (n, p), x in checks.shapes(batch, drainage, bonded=True).items():
            bonded[(drainage, n, p)] = x
        for (n, p), x in (drained if drainage == "drained" else undrained).items():
            unbonded[(drainage, n, p)] = x
    rows = []
    if drained:
        rows.append(checks.check_peak_with_density(drained))
        rows.append(checks.check_peak_linear_in_pressure(drained))
        rows += checks.check_peak_drops(drained)
        rows += checks.check_softening_and_peak_strain(drained)
        rows += checks.check_dilatancy(drained)
        rows += checks.check_coordination(drained)
    else:
        rows.append(checks.Row("drained matrix", "The PFC results (Figs. 6-10).",
                               "no drained unbonded runs", checks.MISSING, "", ""))
    rows += checks.check_fields(fields)
    rows.append(checks.check_laboratory_agreement())
    rows += checks.check_pore_pressure(undrained)
    rows += checks.check_twin(twin)
    rows += checks.check_bonds(bonded, unbonded)
    return rows


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def batch_cost(batch):
    if batch.summary is None or not batch.summary.has("wall_time_s"):
        return None
    total, jobs = 0.0, 0
    for d in batch.summary.row_dicts():
        try:
            total += float(d["wall_time_s"])
            jobs += 1
        except ValueError:
            pass
    return total, jobs


def write_report(batch, rows, figures, fields_source, twin, out_dir):
    counts = {}
    for r in rows:
        counts[r.verdict] = counts.get(r.verdict, 0) + 1
    order = [checks.AGREE, checks.PARTLY, checks.DISAGREE, checks.UNTESTABLE, checks.MISSING]
    lines = ["# The paper reproduced: its stated results beside triaxcal's", ""]
    lines.append("Written by `scripts/reproduce_paper.py` from the batch `%s` (simulation output "
                 "of triaxcal; the paper's numbers from its text). %d stated results: %s." % (
                     os.path.basename(os.path.normpath(batch.path)), len(rows),
                     ", ".join("%d %s" % (counts[v], v) for v in order if v in counts)))
    cost = batch_cost(batch)
    if cost:
        lines.append("")
        lines.append("Cost: %d jobs, %.0f s (%.1f min) of wall time in `batch_summary.csv`." % (
            cost[1], cost[0], cost[0] / 60.0))
    if batch.failed:
        lines.append("")
        lines.append("Runs that did not complete (left out of every rule): %s." % ", ".join(
            "%s %s kPa (%s)" % (j, common.fmt_num(p), s) for j, p, s in batch.failed))
    lines += ["", "Velocity and force measures: %s." % fields_source, "",
              "## Point by point", "",
              "| # | topic | the paper | triaxcal | verdict | rule | evidence |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for k, r in enumerate(rows, start=1):
        lines.append("| %d | %s | %s | %s | **%s** | %s | %s |" % (
            k, _cell(r.topic), _cell(r.paper), _cell(r.ours), r.verdict, _cell(r.rule),
            _cell(r.evidence)))
    explained = [(k, r) for k, r in enumerate(rows, start=1) if r.why]
    if explained:
        lines += ["", "## Why they differ, or cannot be compared", ""]
        for k, r in explained:
            lines.append("- **%d, %s** (%s): %s." % (k, r.topic, r.verdict, r.why.rstrip(".")))
    lines += ["", "## The matrix", "",
              "`matrix.csv`: one row per run. Nominal porosity is the paper's (`sample.method` "
              "`\"distribute\"`); the consolidated one is the sample's before shearing.", "",
              "| drainage | bond (N) | nominal n | consolidated n | confining (kPa) | peak q "
              "(kPa) | strain at peak (%) | E50 (MPa) | final vol. strain (%) | peak u (kPa) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in sorted(batch.runs, key=lambda r: (r.bonded, r.drainage, r.porosity,
                                                r.confining_kPa)):
        m = r.metric
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r.drainage, common.fmt_num(r.bond_N), common.fmt_fixed(r.porosity, 2),
            common.fmt_num(m("porosity_consolidated"), 3), common.fmt_num(r.confining_kPa),
            common.fmt_num(m("peak_deviator_kPa"), 4), common.fmt_num(m("axial_strain_at_peak_pct"),
                                                                     3),
            common.fmt_num(m("E50_MPa"), 3), common.fmt_num(m("final_volumetric_strain_pct"), 3),
            common.fmt_num(m("peak_excess_pore_pressure_kPa"), 4)
            if r.drainage == "undrained" else "-"))
    if twin:
        lines += ["", "Table 2 twin: `%s` (SYNTHETIC reference curves made by triaxcal with "
                  "Table 2's parameters; never lab data)." % os.path.relpath(twin[1], out_dir)]
    if figures:
        lines += ["", "## Figures", ""]
        for f in figures:
            rel = os.path.relpath(f, out_dir)
            lines.append("![%s](%s)" % (os.path.splitext(os.path.basename(f))[0], rel))
            lines.append("")
    path = os.path.join(out_dir, "paper_comparison.md")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines).rstrip() + "\n")
    os.replace(tmp, path)
    return path


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("batch", metavar="BATCH_DIR", help="a triaxcal batch output")
    parser.add_argument("--out", metavar="DIR", help="where to write (default: BATCH_DIR)")
    parser.add_argument("--twin", metavar="CALIBRATION_DIR",
                        help="the Table 2 twin calibration, when the batch has none")
    args = parser.parse_args(argv)
    batch = paper_batch.load_batch(args.batch)
    out_dir = args.out or args.batch
    os.makedirs(out_dir, exist_ok=True)
    twin = batch.calibration()
    if twin is None and args.twin:
        common.require_dir(args.twin)
        twin = (os.path.basename(os.path.normpath(args.twin)), args.twin)
    fields, fields_source = field_rows(batch, out_dir)
    rows = all_rows(batch, fields, twin)
    write_matrix(batch, os.path.join(out_dir, "matrix.csv"))
    figures = paper_figures.all_figures(batch, os.path.join(out_dir, "figures"))
    return write_report(batch, rows, figures, fields_source, twin, out_dir)


if __name__ == "__main__":
    common.cli(main)
