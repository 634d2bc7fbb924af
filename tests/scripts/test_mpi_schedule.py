#!/usr/bin/env python3
"""scripts/mpi_schedule.py on hand-made journals whose schedules are known (~1 s).

    /usr/bin/python3 tests/scripts/test_mpi_schedule.py [-v]
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(os.path.dirname(os.path.dirname(HERE)), "scripts", "mpi_schedule.py")


def write_journal(folder, evaluations, seeds=(1, 2), batches=None, repeats=None):
    """evaluations: per evaluation, {condition: wall time summed over the packings}; batches:
    per evaluation, its payload "batch" (None: none); repeats: per evaluation, the record whose
    runs it took ("repeats_runs_of"; None: it ran its own)."""
    with open(os.path.join(folder, "journal.jsonl"), "w") as f:
        f.write(json.dumps({"format": "header"}) + "\n")
        for i, times in enumerate(evaluations):
            conditions = [{"name": n, "wall_time_s": t} for n, t in times.items()]
            payload = {"packing_seeds": list(seeds), "conditions": conditions}
            if batches is not None and batches[i] is not None:
                payload["batch"] = batches[i]
            if repeats is not None and repeats[i] is not None:
                payload["repeats_runs_of"] = repeats[i]
            f.write(json.dumps({"payload": payload}) + "\n")


def table(folder, *args):
    done = subprocess.run([sys.executable, SCRIPT, folder] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)
    rows = {}
    for line in done.stdout.splitlines()[2:]:
        ranks, workers, total, speedup, mean, peak = line.split()
        rows[int(ranks)] = (float(total), float(speedup), float(mean), int(peak))
    return done.returncode, rows, done.stderr


class Schedule(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp()

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def test_equal_runs_fill_the_ranks_up_to_the_runs_of_an_evaluation(self):
        # 3 conditions x 2 packings of 2 s each, twice: 6 runs per evaluation, 24 s of runs.
        write_journal(self.tmp, [{"a": 4.0, "b": 4.0, "c": 4.0}] * 2)
        code, rows, _ = table(self.tmp, "--ranks", "1", "2", "4", "6", "32")
        self.assertEqual(code, 0)
        self.assertEqual(rows[1], (24.0, 1.0, 1.0, 1))
        self.assertEqual(rows[2], (12.0, 2.0, 2.0, 2))
        # 4 ranks: 6 runs take two rounds (4, then 2): 4 s per evaluation.
        self.assertEqual(rows[4], (8.0, 3.0, 3.0, 4))
        self.assertEqual(rows[6], (4.0, 6.0, 6.0, 6))
        self.assertEqual(rows[32], (4.0, 6.0, 6.0, 6))  # no more than its runs at once

    def test_the_longest_run_bounds_an_evaluation(self):
        # One condition 5x longer: with enough ranks the evaluation lasts as long as it.
        write_journal(self.tmp, [{"long": 20.0, "short": 4.0}], seeds=(1, 2))
        _, rows, _ = table(self.tmp, "--ranks", "4")
        self.assertEqual(rows[4][0], 10.0)
        self.assertAlmostEqual(rows[4][2], 2.4)  # 24 s of runs over 10 s

    def test_evaluations_simulated_together_share_their_ranks(self):
        # A centre, then its 2 finite-difference points in one batch: 4 + 8 runs of 2 s.
        write_journal(self.tmp, [{"a": 4.0, "b": 4.0}] * 3, batches=[None, 1, 1])
        _, rows, _ = table(self.tmp, "--ranks", "4", "8")
        self.assertEqual(rows[4][0], 2.0 + 4.0)  # the centre's 4 runs, then 8 on 4 ranks
        self.assertEqual(rows[8], (2.0 + 2.0, 6.0, 6.0, 8))

    def test_a_repeated_evaluation_runs_nothing_and_leaves_its_batch_whole(self):
        # The centre, 2 batched points, a repeated point journaled between them (no time), and
        # the batch's last point: the same schedule as the 3 batched points together.
        write_journal(self.tmp, [{"a": 4.0, "b": 4.0}, {"a": 4.0, "b": 4.0},
                                 {"a": 4.0, "b": 4.0}, {"a": 0.0, "b": 0.0},
                                 {"a": 4.0, "b": 4.0}],
                      batches=[None, 1, 1, None, 1], repeats=[None, None, None, 0, None])
        code, rows, _ = table(self.tmp, "--ranks", "12")
        self.assertEqual(code, 0)
        # 32 s of runs in 4 s; split at the repeated point it would take 6 s.
        self.assertEqual(rows[12], (2.0 + 2.0, 8.0, 8.0, 12))

    def test_no_journal_exits_2(self):
        code, _, err = table(self.tmp)
        self.assertEqual(code, 2)
        self.assertIn("no journal.jsonl", err)


if __name__ == "__main__":
    unittest.main()
