#!/usr/bin/env python3
"""How far more MPI ranks speed up a calibration, counted from its journal.

    scripts/mpi_schedule.py CALIBRATION_DIR [--ranks 1 2 8 32] [--workers-per-rank 1]

Replays the schedule of `mpirun -np N triaxcal calibrate` on the run times a finished (or
partial) calibration journaled: each batch's runs are handed out longest expected first (as long
as the condition's run of the previous batch took), each to the first worker free, and the next
batch starts when the last run of this one ends (the search needs its values). A batch is one
evaluation's runs (its conditions x packing seeds, each run taking its condition's journaled
wall time divided by the packings), or those of the evaluations simulated together (the
finite-difference points of a Jacobian or of the identifiability step: the records with the
same payload "batch"). An evaluation that took an earlier one's runs ("repeats_runs_of") ran
nothing and is left out. Prints, per number of ranks: the time the evaluations take, the speed-up over
one worker, and the runs in flight at once (mean over the time, and at most). The rank's own
work between evaluations (the optimiser, the journal) is left out: milliseconds against runs of
seconds. Preparation of the shared starts is left out too.
"""

import argparse
import heapq
import json
import os
import sys


def evaluations(journal_path):
    """Per batch: [(condition, seconds per run)] of its evaluations x packings; and the number
    of evaluations."""
    out = []
    count = 0
    where = {}  # batch number -> its index in out
    with open(journal_path) as f:
        lines = f.read().splitlines()[1:]
    for line in lines:
        if not line.strip():
            continue
        payload = json.loads(line).get("payload", {})
        # An evaluation that took an earlier one's runs ran nothing (its stronger bonds would
        # repeat them); it is journaled between its batch's others.
        if "repeats_runs_of" in payload:
            continue
        seeds = payload.get("packing_seeds") or [payload.get("packing_seed")]
        runs = []
        for condition in payload.get("conditions", []):
            seconds = float(condition.get("wall_time_s") or 0.0) / max(1, len(seeds))
            runs += [(condition.get("name", "?"), seconds)] * len(seeds)
        if not runs:
            continue
        count += 1
        batch = payload.get("batch")
        if batch is not None and batch in where:
            out[where[batch]] += runs
        else:
            if batch is not None:
                where[batch] = len(out)
            out.append(runs)
    return out, count


def schedule(evaluation_runs, workers):
    """Total time, busy time and peak runs in flight of the evaluations on `workers`."""
    total = busy = 0.0
    peak = 0
    previous = {}
    for runs in evaluation_runs:
        # Longest expected first (the previous evaluation's time of the condition; unknown last),
        # ties in input order: calibrate/evaluation.h LongestFirst.
        order = sorted(range(len(runs)), key=lambda i: -previous.get(runs[i][0], 0.0))
        free = [0.0] * min(workers, len(runs))
        heapq.heapify(free)
        end = 0.0
        for i in order:
            start = heapq.heappop(free)
            finish = start + runs[i][1]
            end = max(end, finish)
            heapq.heappush(free, finish)
        total += end
        busy += sum(seconds for _, seconds in runs)
        peak = max(peak, min(workers, len(runs)))
        previous = {name: seconds for name, seconds in runs}
    return total, busy, peak


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("calibration_dir")
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2, 8, 32])
    parser.add_argument("--workers-per-rank", type=int, default=1)
    args = parser.parse_args(argv)
    journal = os.path.join(args.calibration_dir, "journal.jsonl")
    if not os.path.isfile(journal):
        print("mpi_schedule: %s: no journal.jsonl" % args.calibration_dir, file=sys.stderr)
        return 2
    if min(args.ranks) < 1 or args.workers_per_rank < 1:
        print("mpi_schedule: --ranks and --workers-per-rank must be >= 1", file=sys.stderr)
        return 2
    runs, count = evaluations(journal)
    if not runs:
        print("mpi_schedule: %s holds no evaluation with runs" % journal, file=sys.stderr)
        return 2
    per = sorted({len(r) for r in runs})
    print("%d evaluations in %d batches of %s runs, %.1f s of runs in all" %
          (count, len(runs), "/".join(map(str, per)), sum(s for r in runs for _, s in r)))
    print("ranks  workers  evaluations_s  speedup  runs_in_flight_mean  runs_in_flight_max")
    serial, _, _ = schedule(runs, 1)
    for ranks in args.ranks:
        workers = ranks * args.workers_per_rank
        total, busy, peak = schedule(runs, workers)
        print("%5d  %7d  %13.1f  %7.2f  %19.2f  %18d" %
              (ranks, workers, total, serial / total, busy / total, peak))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
