#!/usr/bin/env bash
# Runs `triaxcal bench` once per thread count and appends one row per run to
# docs/bench/bench_log.md: the date, the host (CPU model, cores, load average before the run:
# the 2-core machine is shared, and a loaded host runs slower), the commit (with "+changes" when
# the work tree differs from it), the exact command and its result. The README quotes its bench
# figures from this log.
#
#   scripts/bench_log.sh                 # 1 and 2 threads, the default 5,000 steps
#   THREADS="1 2" BENCH_ARGS="--bonds" scripts/bench_log.sh
#   THREADS=1 BENCH_ARGS="--reference-loop" scripts/bench_log.sh   # one thread only
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${BUILD_DIR:-build}
log=docs/bench/bench_log.md
threads_list=${THREADS:-1 2}
bench_args=${BENCH_ARGS:-}
binary="$build_dir/triaxcal"
[ -x "$binary" ] || { echo "bench_log: no $binary (run scripts/setup.sh)" >&2; exit 1; }

commit=$(git rev-parse --short=12 HEAD)
git diff --quiet HEAD -- kernel calibrate CMakeLists.txt || commit="$commit+changes"
# The model name alone can be as vague as "AMD EPYC": the family and model numbers tell the
# generation, and the widest AVX the build can use changes the bench.
cpu="$(lscpu | sed -n 's/^Model name: *//p' | head -1) (family $(lscpu | sed -n 's/^CPU family: *//p' | head -1), model $(lscpu | sed -n 's/^Model: *//p' | head -1)$(grep -qw avx512f /proc/cpuinfo && echo ', AVX-512'))"
cores=$(nproc)

if [ ! -f "$log" ]; then
  cat > "$log" <<'HEADER'
# `triaxcal bench` log

One row per run, appended by `scripts/bench_log.sh`; the README's bench figures cite rows here.
The bench times the kernel on the paper-size sample (about 9,000 spheres; `triaxcal bench`
prints where the time goes). The host is shared: the load average before each run is given, and
runs on a loaded host are slower. Compare rows of the same host and hour.

| date (UTC) | host CPU | cores | load 1 min | commit | command | particles | steps | time step (s) | particle-steps/s | wall (s) | rebuilds | ms per rebuild |
|---|---|---|---|---|---|---|---|---|---|---|---|---|
HEADER
fi

for threads in $threads_list; do
  load=$(cut -d' ' -f1 /proc/loadavg)
  # shellcheck disable=SC2086
  # --reference-loop is single-threaded and refuses --threads.
  if [[ " $bench_args " == *" --reference-loop "* ]]; then
    command="$binary bench $bench_args --json"
  else
    command="$binary bench --threads $threads $bench_args --json"
  fi
  json=$($command)
  row=$(python3 -c '
import json, sys
d = json.loads(sys.stdin.read())
step = "%.4g" % d["time_step_s"] if "time_step_s" in d else "-"
# The neighbour search share of the timed steps over the rebuilds (the reference loop has none).
split = d.get("time_split_pct", {})
rebuild_ms = ("%.2f" % (10.0 * split["neighbor_search"] * d["wall_time_s"] / d["rebuilds"])
              if split and d["rebuilds"] > 0 else "-")
print("%d | %d | %s | %.3e | %.2f | %d | %s" % (d["particles"], d["steps"], step,
      d["particle_steps_per_s"], d["wall_time_s"], d["rebuilds"], rebuild_ms))
' <<<"$json")
  date=$(date -u +%Y-%m-%dT%H:%MZ)
  echo "| $date | $cpu | $cores | $load | $commit | \`${command//  / }\` | $row |" >> "$log"
  tail -1 "$log"
done
