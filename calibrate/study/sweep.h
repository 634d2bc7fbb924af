// `triaxcal sweep`: how the macroscopic response of the triaxial test depends on micro-parameters,
// the porosity and the confining pressure. A sweep job names a base test (a `triaxcal run` job),
// a design (calibrate/study/sweep_design.h) and the parameters it moves; each design point is the
// base job with those keys set, parsed by calibrate/config like any run job; the points run in
// parallel through RunTriaxialBatch, each finished point is journaled (calibrate/io/journal.h) so a
// killed sweep resumes where it stopped, and the responses and sensitivities are written as CSV.
//
// Sweep job schema (units in the key names; unknown keys rejected at every level):
//   "base":       a `triaxcal run` job (an object, exactly as in experiments/README.md), or the
//                 path of one, relative to the sweep file. It runs at one confining pressure
//                 unless test.confining_kPa is a swept parameter.
//   "design":     "type": "oat" | "grid" | "lhs" | "morris" (required);
//                 "points" 10 (lhs: number of points, >= 2);
//                 "trajectories" 10 (morris: r >= 2), "levels" 4 (morris: p, even >= 2);
//                 "seed" 1 (lhs, morris);
//                 "share_packings" true (points with the same sample, servo, engine, wall
//                 friction and confining pressure shear one packing, prepared once: common
//                 random numbers, and the same result a lone run of that point gives).
//   "parameters": a non-empty list of objects:
//                 "key" (required): the job key moved, one of kSweepableKeys below;
//                 "values": [..] (oat, grid: distinct numbers), or "min", "max" with "levels"
//                 (oat, grid: that many evenly spaced values, ends included) or without it
//                 (lhs, morris: the range);
//                 "scale": "linear" (default) or "log" (kn, strengths: equal ratios; min > 0).
//   "output":     "point_files" true (points/point_<n>/{curve.csv, summary.json, resolved.json}),
//                 "fields" false (with point_files: each point's field snapshots at the base's
//                 test.snapshot_strains_pct into points/point_<n>/fields/).
// OAT designs take each parameter's base value from the base job.
//
// Output directory (absent or empty for a new sweep; a sweep's own folder to resume it):
//   resolved.json        the sweep job with every default filled in (the base as written, so
//                        keys that default to others, e.g. walls.kn_N_per_m, still follow them)
//   base_resolved.json   the base job with every default filled in, for reading
//   design.csv           point, trajectory, step, changed_parameter, direction, <parameters>
//   journal.jsonl        one record per computed point (calibrate/io/journal.h): resume state
//   points/point_<n>/    per point, as written by `triaxcal run` for one pressure
//   table.csv            point, <parameter columns>, <kSweepResponses>, status, message
//                        (one row per design point; responses empty unless status completed)
//   sensitivity.csv      oat and morris designs: calibrate/study/sweep_sensitivity.h
//   sweep_summary.json   the build ("triaxcal": calibrate/output/build_info.h), counts,
//   completeness,
//                        timing, notes
// table.csv and sensitivity.csv are made from the journal alone, so a resumed sweep writes the
// same bytes as an uninterrupted one.
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibrate/evaluation.h"
#include "calibrate/job/config.h"
#include "calibrate/study/sweep_design.h"

namespace triaxcal::calibrate {

inline constexpr const char* kSweepSummaryFormat = "triaxcal-sweep-summary/1";

// The job keys a sweep may move, and their table columns.
struct SweepableKey {
  const char* key;     // "contact.friction"
  const char* column;  // "friction"
};
const std::vector<SweepableKey>& SweepableKeys();

// The responses of every point, in table.csv's order (calibrate/output/run_outputs.h defines them;
// bonds_broken = tensile + shear breaks at the end; porosity_consolidated before shearing).
const std::vector<std::string>& SweepResponseNames();

struct SweepParameter {
  std::string key;         // the job key, e.g. "contact.friction"
  DesignParameter design;  // design.name is the table column
};

struct SweepOutputOptions {
  bool point_files = true;
  bool fields = false;
};

struct SweepJob {
  nlohmann::json base_document;  // the base run job as written (loaded if given as a path)
  RunConfig base;                // ... and parsed
  DesignOptions design;
  bool share_packings = true;
  std::vector<SweepParameter> parameters;
  SweepOutputOptions output;
};

// Parses a sweep document; `job_dir` resolves a base given as a path. Throws ConfigError naming
// the key (base errors carry the "base." prefix), the value and the rule.
SweepJob ParseSweepJob(const nlohmann::json& document, const std::string& job_dir);

// Reads and parses a sweep file (invalid JSON and repeated keys rejected); messages start with
// "<path>: ".
SweepJob LoadSweepJob(const std::string& path);

// The sweep job with every default filled in; ParseSweepJob of it gives the same job.
nlohmann::json ResolvedSweepJson(const SweepJob& job);

// The design of a job and each point's run job, validated. Throws ConfigError naming the point,
// its values and the key a point's value breaks ("point 3 (porosity = 0.95): base.sample.porosity
// = 0.95: must be in [0.2, 0.9]").
struct SweepPlan {
  Design design;
  std::vector<DesignParameter> parameters;
  std::vector<RunConfig> configs;  // one per design point
  // Identifies what a journaled point means: the base as written (threads aside) and the keys
  // moved. A changed design (more points, another seed) keeps the journal; changed base or keys
  // do not.
  std::string fingerprint;
};
SweepPlan PlanSweep(const SweepJob& job);

// What a run of the sweep did.
struct SweepOutcome {
  std::size_t points = 0;     // design points
  std::size_t runs = 0;       // distinct points (a Morris design may repeat one)
  std::size_t replayed = 0;   // distinct points found in the journal
  std::size_t computed = 0;   // distinct points run now
  std::size_t completed = 0;  // design points whose run completed
  std::size_t failed = 0;     // design points whose run failed physically
  bool complete = false;      // every design point has a result
  bool stopped = false;       // keep_going said stop before the end
  double wall_time_s = 0.0;
};

struct SweepRunOptions {
  BatchOptions batch;
  // Polled by every run; false stops the sweep (the runs in flight are not journaled).
  std::function<bool()> keep_going;
  // One line per event (a point finished, a packing prepared), for the command's output.
  std::function<void(const std::string&)> log;
};

// Runs (or resumes) the sweep into `out_dir` (see the file comment). Throws ConfigError for a
// used directory that holds no sweep journal and JournalError for another sweep's journal.
SweepOutcome RunSweep(const SweepJob& job, const std::string& out_dir,
                      const SweepRunOptions& options);

}  // namespace triaxcal::calibrate
