#!/usr/bin/env python3
"""`mpirun -np N triaxcal calibrate|sweep|batch` against one process, on tiny jobs.

    /usr/bin/python3 tests/scripts/test_mpi.py TRIAXCAL [-v]

The jobs of tests/data/mpi/ (a 3-condition twin calibration with a density search, a 5-point
sweep with shared packings and fields, a batch of a run, that sweep and that calibration; about
240 spheres each) run as one process and under `mpirun --oversubscribe -np 2` and `-np 3` on this
machine's cores. Every output file must be the same, byte for byte, once the wall-clock timings
are taken out (and, in journals, once the records are put in point order: records are appended
as runs finish, which no number of workers fixes). Then rank 1 of a running calibration is killed:
the job must end (not hang) with mpirun's word on the killed rank, and running it again must
resume from the journal; then rank 0 is asked to stop (SIGTERM) and the job must end again;
the last rerun must end with the one-process outputs. A bad job file must exit 2 with one
message. ~2-3 min on 2 cores.

Without MPI in the build (`triaxcal --version` ends "without MPI") or without mpirun, it prints
TRIAXCAL_TEST_SKIPPED and ctest reports it skipped.
"""

import csv
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
JOBS = os.path.join(REPO, "tests", "data", "mpi")
TRIAXCAL = None

# Keys and columns that hold wall-clock time (they differ between any two runs) and the journal
# fields that depend on them (a record's checksum covers its wall time; its index, the order).
TIMING = re.compile(r"(wall_time|_time_s|seconds|particle_steps_per_s|finished_at|^checksum$)")
# What a resumed calibration counts of its own: the evaluations it computed and replayed, the
# steps it spent preparing again the packings the killed process had in memory, and the numbers
# of the batches it simulated its finite-difference points in (a batch cut by the kill is
# finished in a new one).
RESUME_BOOKKEEPING = re.compile(
    r"^(computed_this_run|replayed_from_journal|preparation_steps|batch)$")


def mpi_environment():
    env = dict(os.environ)
    env["OMP_WAIT_POLICY"] = "PASSIVE"
    # CI runs as root; Open MPI refuses that without these.
    env["OMPI_ALLOW_RUN_AS_ROOT"] = "1"
    env["OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"] = "1"
    # A container without a network: shared memory and loopback only.
    env.setdefault("OMPI_MCA_btl", "self,vader,tcp")
    env.setdefault("OMPI_MCA_btl_tcp_if_include", "lo")
    env.setdefault("OMPI_MCA_oob_tcp_if_include", "lo")
    return env


def command(ranks, args):
    base = [TRIAXCAL] + args
    if ranks == 1:
        return base
    return ["mpirun", "--oversubscribe", "-np", str(ranks)] + base


def run(ranks, args, cwd, timeout=300):
    return subprocess.run(command(ranks, args), cwd=cwd, env=mpi_environment(), timeout=timeout,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def without_timings(value, leave_out=TIMING):
    if isinstance(value, dict):
        return {k: without_timings(v, leave_out) for k, v in value.items()
                if not leave_out.search(k)}
    if isinstance(value, list):
        return [without_timings(v, leave_out) for v in value]
    if isinstance(value, str) and value.startswith("{"):
        try:  # a summary kept as text (best_fit.json)
            return without_timings(json.loads(value), leave_out)
        except ValueError:
            return value
    return value


def normalised(path, root, leave_out=TIMING):
    """What of a file must not depend on the number of ranks."""
    name = os.path.basename(path)
    with open(path, "rb") as f:
        data = f.read()
    if name.endswith(".log"):
        return None  # progress lines, with timings
    text = data.decode("utf-8", errors="replace").replace(root, "<out>")
    if name.endswith(".jsonl"):
        lines = [without_timings(json.loads(line), leave_out) for line in text.splitlines()
                 if line]
        header, records = lines[:1], lines[1:]
        for r in records:
            r.pop("index", None)
        records.sort(key=lambda r: json.dumps(r.get("x_bits", r.get("x")), sort_keys=True))
        return header + records
    if name.endswith(".json"):
        return without_timings(json.loads(text), leave_out)
    if name.endswith(".csv"):
        rows = list(csv.reader(io.StringIO(text)))
        if not rows:
            return rows
        keep = [i for i, column in enumerate(rows[0]) if not leave_out.search(column)]
        return [[row[i] for i in keep if i < len(row)] for row in rows]
    return data


def folder_contents(root, leave_out):
    out = {}
    for folder, _, files in os.walk(root):
        for name in files:
            path = os.path.join(folder, name)
            value = normalised(path, root, leave_out)
            if value is not None:
                out[os.path.relpath(path, root)] = value
    return out


def differences(a, b, leave_out=TIMING):
    ca, cb = folder_contents(a, leave_out), folder_contents(b, leave_out)
    diffs = sorted(set(ca) ^ set(cb))
    diffs += sorted(k for k in set(ca) & set(cb) if ca[k] != cb[k])
    return diffs


def built_with_mpi():
    version = subprocess.run([TRIAXCAL, "--version"], stdout=subprocess.PIPE, text=True).stdout
    return version.rstrip().endswith(", MPI") and shutil.which("mpirun") is not None


class SameAnswersOnAnyNumberOfRanks(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="triaxcal_mpi_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def check_same(self, args, ranks_list=(2, 3)):
        results = {}
        for ranks in (1,) + tuple(ranks_list):
            out = os.path.join(self.tmp, "np%d" % ranks)
            done = run(ranks, args + ["--out", out], cwd=JOBS)
            self.assertEqual(done.returncode, 0, "np %d:\n%s" % (ranks, done.stdout[-3000:]))
            results[ranks] = out
        for ranks in ranks_list:
            self.assertEqual(differences(results[1], results[ranks]), [],
                             "outputs of -np %d differ from one process" % ranks)
        return results

    def test_calibration(self):
        out = self.check_same(["calibrate", "tiny_calibration.json"])
        with open(os.path.join(out[2], "calibration.json")) as f:
            self.assertTrue(json.load(f)["complete"])

    def test_sweep(self):
        out = self.check_same(["sweep", "tiny_sweep.json"])
        fields = os.path.join(out[3], "points", "point_0001", "fields")
        self.assertTrue(os.listdir(fields), "the fields a rank other than 0 wrote are missing")

    def test_batch(self):
        out = self.check_same(["batch", "tiny_batch.json"], ranks_list=(2,))
        with open(os.path.join(out[2], "batch_summary.csv")) as f:
            statuses = [row["status"] for row in csv.DictReader(f)]
        self.assertEqual(statuses, ["completed"] * 3)

    def test_bad_input_ends_every_rank_with_one_message(self):
        bad = os.path.join(self.tmp, "bad.json")
        with open(os.path.join(JOBS, "tiny_sweep.json")) as f:
            job = json.load(f)
        job["base"] = os.path.join(JOBS, job["base"])
        job["colour"] = "red"
        with open(bad, "w") as f:
            json.dump(job, f)
        done = run(2, ["sweep", bad, "--out", os.path.join(self.tmp, "bad_out")], cwd=self.tmp,
                   timeout=60)
        self.assertEqual(done.returncode, 2, done.stdout)
        self.assertEqual(done.stdout.count("unknown key 'colour'"), 1, done.stdout)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "bad_out")))


def rank_processes(mpirun_pid):
    """pid by rank of the processes mpirun started."""
    ranks = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % entry) as f:
                parent = int(f.read().rsplit(")", 1)[1].split()[1])
            if parent != mpirun_pid:
                continue
            with open("/proc/%s/environ" % entry, "rb") as f:
                env = dict(v.split(b"=", 1) for v in f.read().split(b"\0") if b"=" in v)
        except (OSError, ValueError, IndexError):
            continue
        if b"OMPI_COMM_WORLD_RANK" in env:
            ranks[int(env[b"OMPI_COMM_WORLD_RANK"])] = int(entry)
    return ranks


def journal_records(out):
    try:
        with open(os.path.join(out, "journal.jsonl")) as f:
            return max(0, len(f.read().splitlines()) - 1)
    except OSError:
        return 0


class KilledRank(unittest.TestCase):
    def interrupt(self, args, rank, sig, records):
        """Starts `mpirun -np 2 triaxcal <args>`, sends `sig` to `rank` once the journal holds
        `records` evaluations; the job's output and exit code, once it ended."""
        out = args[args.index("--out") + 1]
        job_process = subprocess.Popen(command(2, args), cwd=JOBS, env=mpi_environment(),
                                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                       text=True)
        try:
            deadline = time.time() + 120
            while journal_records(out) < records and time.time() < deadline:
                time.sleep(0.1)
            self.assertGreaterEqual(journal_records(out), records, "the job never journaled")
            ranks = rank_processes(job_process.pid)
            self.assertIn(rank, ranks, "rank %d not among mpirun's children: %s" % (rank, ranks))
            os.kill(ranks[rank], sig)
            output, _ = job_process.communicate(timeout=60)  # ended, not hung
        finally:
            if job_process.poll() is None:
                job_process.kill()
        return output, job_process.returncode

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="triaxcal_mpi_kill_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_killed_rank_ends_the_job_and_the_rerun_resumes(self):
        job = ["calibrate", "tiny_calibration.json"]
        serial = os.path.join(self.tmp, "serial")
        self.assertEqual(run(1, job + ["--out", serial], cwd=JOBS).returncode, 0)

        out = os.path.join(self.tmp, "killed")
        # Rank 1 killed outright once 2 evaluations are journaled; resumed, rank 0 asked to stop
        # (SIGTERM, as a scheduler's time limit) once 5 are: each time the job ends, not hangs.
        for rank, sig, records in ((1, signal.SIGKILL, 2), (0, signal.SIGTERM, 5)):
            output, code = self.interrupt(job + ["--out", out], rank, sig, records)
            self.assertNotEqual(code, 0, output[-2000:])
            if sig == signal.SIGKILL:
                self.assertRegex(output, r"rank 1|signal 9|Killed", output[-2000:])
            self.assertGreaterEqual(journal_records(out), records)

        again = run(2, job + ["--out", out], cwd=JOBS)
        self.assertEqual(again.returncode, 0, again.stdout[-3000:])
        self.assertIn("resuming", again.stdout)
        leave_out = re.compile(TIMING.pattern + "|" + RESUME_BOOKKEEPING.pattern)
        self.assertEqual(differences(serial, out, leave_out), [],
                         "the resumed job's outputs differ from one uninterrupted process")


def main():
    global TRIAXCAL
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    TRIAXCAL = os.path.abspath(sys.argv.pop(1))
    if not built_with_mpi():
        print("TRIAXCAL_TEST_SKIPPED: this triaxcal was built without MPI, or mpirun is missing")
        return
    unittest.main()


if __name__ == "__main__":
    main()
