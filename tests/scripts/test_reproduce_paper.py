#!/usr/bin/env python3
"""Test of scripts/reproduce_paper.py on a tiny reproduction batch simulated for the test.

    /usr/bin/python3 tests/scripts/test_reproduce_paper.py TRIAXCAL [-v]

Runs `TRIAXCAL batch tests/data/paper_batch/tiny_reproduce.json` (7 jobs, 14 runs of ~400
spheres, drained, undrained and bonded, fields at 100 kPa for the paper's two densities; ~15 s
on one core), then the script, and checks that every result the paper states has its row, that
the rows' verdicts follow their rules on the batch's own numbers, that the report reads back the
same when the fields are gone, and that bad input exits 2. The rules themselves are checked on
hand-made numbers where the verdict is known in advance.
"""

import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
SCRIPT = os.path.join(REPO, "scripts", "reproduce_paper.py")
BATCH_JOB = os.path.join(REPO, "tests", "data", "paper_batch", "tiny_reproduce.json")
sys.path.insert(0, os.path.join(REPO, "scripts", "plot"))

import paper_checks  # noqa: E402

TRIAXCAL = None
# One row per result the paper states (docs/paper_facts.md: "Stated results", the laboratory's
# Fig. 3 statements and Table 2): the report must have each, whatever the batch holds.
TOPICS = [
    "peak strength vs density", "peak strength vs pressure",
    "peak drop 0.32 -> 0.45 at 100 kPa", "peak drop 0.32 -> 0.45 at 200 kPa",
    "peak drop 0.32 -> 0.45 at 300 kPa", "softening vs pressure", "peak strain vs pressure",
    "contraction then dilatancy", "dilatancy vs pressure", "dilatancy vs density",
    "no dilatancy at 300 kPa", "coordination rises then falls", "coordination vs density",
    "late coordination drop", "velocity field order", "radial outflow",
    "homogeneous forces at 0 %", "core force column", "agreement with the laboratory by pressure",
    "pore pressure rises then falls", "pore pressure vs density", "pore pressure vs pressure",
    "Table 2 twin recovery", "the 5 kN bond never breaks", "what the unbreakable bond does",
]
VERDICTS = {"agree", "partly", "disagree", "not testable", "not in this batch"}


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def report_rows(path):
    rows = {}
    with open(path) as f:
        for line in f:
            m = re.match(r"^\| (\d+) \| (.*?) \| (.*) \| \*\*(.*?)\*\* \| (.*) \| (.*) \|$",
                         line.rstrip("\n"))
            if m:
                rows[m.group(2)] = {"ours": m.group(3), "verdict": m.group(4)}
    return rows


class TinyBatch(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="reproduce_paper_")
        cls.batch = os.path.join(cls.tmp, "batch")
        done = subprocess.run([TRIAXCAL, "batch", BATCH_JOB, "--out", cls.batch, "--quiet"],
                              capture_output=True, text=True, timeout=600)
        if done.returncode != 0:
            raise RuntimeError("triaxcal batch failed (%d): %s" % (done.returncode, done.stderr))
        cls.result = subprocess.run(["/usr/bin/python3", SCRIPT, cls.batch], capture_output=True,
                                    text=True, timeout=600)
        cls.report = os.path.join(cls.batch, "paper_comparison.md")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_every_stated_result_has_a_row_with_a_verdict(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        rows = report_rows(self.report)
        for topic in TOPICS:
            found = [t for t in rows if t == topic or t.startswith(topic.replace(" recovery", ""))]
            self.assertTrue(found, "no row for '%s' (rows: %s)" % (topic, sorted(rows)))
        for topic, row in rows.items():
            self.assertIn(row["verdict"], VERDICTS, topic)

    def test_verdicts_follow_the_batch(self):
        rows = report_rows(self.report)
        # The tiny batch runs 100 and 300 kPa only: the 200 kPa drop cannot be computed.
        self.assertEqual(rows["peak drop 0.32 -> 0.45 at 200 kPa"]["verdict"],
                         "not in this batch")
        self.assertNotEqual(rows["peak drop 0.32 -> 0.45 at 100 kPa"]["verdict"],
                            "not in this batch")
        # No calibration job and no --twin: the twin row says so instead of inventing numbers.
        self.assertEqual(rows["Table 2 twin recovery"]["verdict"], "not in this batch")
        # A 5 kN bond against forces of order sigma d^2 ~ 0.1 N: none breaks, and the row quotes
        # the largest load found in the curves, below the strength.
        bond = rows["the 5 kN bond never breaks"]
        self.assertEqual(bond["verdict"], "agree")
        loads = [float(x) for x in re.findall(r"largest (?:tension|shear force)[^0-9]*([0-9.e+-]+) N",
                                              bond["ours"])]
        self.assertEqual(len(loads), 2, bond["ours"])
        self.assertTrue(all(0 < x < 5000 for x in loads), loads)
        # Peak strength against pressure is read from the runs: recompute one pair by hand.
        matrix = read_csv(os.path.join(self.batch, "matrix.csv"))
        self.assertEqual(len(matrix), 14)
        peaks = {(r["job"], r["confining_kPa"]): float(r["peak_deviator_kPa"]) for r in matrix}
        drop = peaks[("drained_n32", "100")] - peaks[("drained_n45", "100")]
        self.assertIn(paper_checks._n(drop), rows["peak drop 0.32 -> 0.45 at 100 kPa"]["ours"])

    def test_field_measures_cover_both_densities_and_every_snapshot(self):
        rows = read_csv(os.path.join(self.batch, "field_measures.csv"))
        self.assertEqual(len(rows), 2 * 2 * 4)  # n 0.38 and 0.40, 100 and 300 kPa, 4 strains
        for r in rows:
            for key in ("top_down_fraction", "bottom_up_fraction", "wall_outflow_fraction"):
                self.assertGreaterEqual(float(r[key]), 0.0)
                self.assertLessEqual(float(r[key]), 1.0)
            self.assertLessEqual(float(r["velocity_order_r2"]), 1.0)
            self.assertGreater(float(r["core_force_ratio"]), 0.0)
        for name in ("fig03_pore_pressure", "fig06_stress_strain", "fig07_peak_strength",
                     "fig08_volumetric", "fig10_coordination", "fig11_velocity_n38",
                     "fig12_force_chains_n40", "table2_bond_loads"):
            path = os.path.join(self.batch, "figures", name + ".png")
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", path)

    def test_the_report_reads_back_without_the_fields(self):
        # What gets committed: the batch without its multi-megabyte fields/ folders.
        copy = os.path.join(self.tmp, "committed")
        shutil.copytree(self.batch, copy, ignore=shutil.ignore_patterns("fields", "figures"))
        done = subprocess.run(["/usr/bin/python3", SCRIPT, copy], capture_output=True, text=True,
                              timeout=600)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertEqual(report_rows(os.path.join(copy, "paper_comparison.md")),
                         report_rows(self.report))

    def test_a_folder_that_is_no_batch_exits_2_naming_it(self):
        empty = os.path.join(self.tmp, "empty")
        os.makedirs(empty)
        done = subprocess.run(["/usr/bin/python3", SCRIPT, empty], capture_output=True,
                              text=True, timeout=60)
        self.assertEqual(done.returncode, 2)
        self.assertIn(empty, done.stderr)
        self.assertNotIn("Traceback", done.stderr)


class FakeRun:
    def __init__(self, porosity_consolidated):
        self.summary = {"porosity_consolidated": porosity_consolidated}

    def metric(self, key):
        return self.summary.get(key)


class Shape:
    """The part of paper_checks.Shape the peak-drop rule reads: the peak and the run's summary."""

    def __init__(self, peak, porosity_consolidated):
        self.peak = peak
        self.run = FakeRun(porosity_consolidated)


class Rules(unittest.TestCase):
    def test_peak_drop_within_a_quarter_of_the_paper_agrees(self):
        # The paper: 46.7 kPa at 100 kPa. 56 kPa is +20 % (agree), 60 kPa +28 % (disagree).
        for loose_peak, verdict in ((100.0 - 56.0, "agree"), (100.0 - 60.0, "disagree")):
            s = {(0.32, 100.0): Shape(100.0, 0.37), (0.45, 100.0): Shape(loose_peak, 0.43)}
            rows = {r.topic: r for r in paper_checks.check_peak_drops(s)}
            self.assertEqual(rows["peak drop 0.32 -> 0.45 at 100 kPa"].verdict, verdict)
            self.assertEqual(rows["peak drop 0.32 -> 0.45 at 200 kPa"].verdict,
                             "not in this batch")

    def test_a_trend_with_exceptions_is_partly_or_disagree(self):
        self.assertEqual(paper_checks._share_verdict(5, 5), "agree")
        self.assertEqual(paper_checks._share_verdict(4, 5), "partly")
        self.assertEqual(paper_checks._share_verdict(1, 2), "partly")  # one of the two densities
        self.assertEqual(paper_checks._share_verdict(2, 5), "disagree")
        self.assertEqual(paper_checks._share_verdict(0, 0), "not in this batch")


if __name__ == "__main__":
    if len(sys.argv) < 2 or not os.access(sys.argv[1], os.X_OK):
        sys.exit("usage: test_reproduce_paper.py TRIAXCAL [-v] (TRIAXCAL: the built binary)")
    TRIAXCAL = os.path.abspath(sys.argv.pop(1))
    unittest.main()
