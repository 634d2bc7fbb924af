#include "calibrate/fit/dem_simulator.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <system_error>
#include <utility>

#include "calibrate/distributed/byte_archive.h"
#include "calibrate/distributed/output_role.h"
#include "calibrate/distributed/ranks.h"
#include "calibrate/distributed/result_codec.h"
#include "calibrate/distributed/task_distribution.h"
#include "calibrate/fit/batch_progress.h"
#include "calibrate/fit/calibration_format.h"
#include "calibrate/io/checksum.h"
#include "calibrate/io/output_files.h"
#include "kernel/core/error.h"
#include "kernel/protocol/sample_preparation.h"
#include "kernel/state/packing_io.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using format::Clock;
using format::CreateFolder;
using format::Hex;
using format::SecondsSince;
using format::Short;
using nlohmann::json;

// Folds one snapshot's contact forces into the bond activity of its test.
void AddSnapshot(const kernel::FieldSnapshot& snapshot, BondActivity* a) {
  for (const kernel::ContactField& c : snapshot.contacts) {
    a->max_normal_force_N = std::max(a->max_normal_force_N, c.normal_force);
    a->max_shear_force_N = std::max(a->max_shear_force_N, c.shear_force);
    if (c.bonded) {
      a->max_bond_tension_N = std::max(a->max_bond_tension_N, -c.normal_force);
      a->max_bond_shear_N = std::max(a->max_bond_shear_N, c.shear_force);
    }
  }
}

std::string PackingKey(const CalibrationJob& job, const kernel::TriaxialOptions& o,
                       std::size_t condition) {
  // Everything the shared start reads (MakeCompactionStart, and the reference preparation at
  // the approach contacts): the sample, engine, wall friction and servo settings of the
  // resolved job, the porosity, confining stress and seed. The contact section does not enter:
  // the start is made at the approach contacts, whatever the candidate's.
  json key = job.resolved["simulation"];
  key.erase("contact");
  key.erase("test");
  key["engine"].erase("threads");
  // Read only after preparation (kernel::TriaxialOptions); absent from older jobs' keys.
  key["engine"].erase("time_step_limit_fraction");
  EraseKeysOlderJobsLacked(o.sample, &key["sample"]);
  EraseLawKeysOlderJobsLacked(&key["walls"]);
  key["porosity_bits"] = Hex(o.sample.porosity);
  key["confining_bits"] = Hex(o.confining_stress);
  key["seed"] = o.sample.seed;
  key["preparation"] = "candidate_contacts_from_shared_start";
  return job.conditions[condition].name + "_seed" + std::to_string(o.sample.seed) + "_" +
         Fnv1a64Hex(key.dump()) + ".packing";
}

}  // namespace

namespace {

// How a shared start's preparation ended, for the ranks of an MPI job that did not prepare it
// (a start made is read from the files its rank wrote: StartFor).
std::string EncodeStartOutcome(const DemSimulator::StartOrFailure& entry) {
  distributed::ByteWriter w;
  w(entry.status, entry.message);
  return w.Take();
}

DemSimulator::StartOrFailure DecodeStartOutcome(const std::string& bytes) {
  DemSimulator::StartOrFailure entry;
  distributed::ByteReader r(bytes);
  r(entry.status, entry.message);
  r.ExpectEnd();
  return entry;
}

}  // namespace

DemSimulator::DemSimulator(const CalibrationJob& job, DemSimulatorOptions options)
    : job_(&job), options_(std::move(options)) {}

namespace {

// The contacts a condition's reference packing is prepared with: the approach stiffness, and
// the largest preparation friction as the consolidation friction, so that its porosity is the
// preparation model's (kernel::PreparationPorosityModel) at its own friction.
kernel::LinearContactParams ApproachContacts(const kernel::SampleOptions& sample) {
  kernel::LinearContactParams c;
  c.normal_stiffness = sample.approach_normal_stiffness;
  c.shear_stiffness = sample.approach_normal_stiffness / sample.approach_stiffness_ratio;
  c.friction = sample.max_generation_friction;
  return c;
}

std::string StartPath(const std::string& reference_path) { return reference_path + ".start"; }
// What the reference preparation learnt, kept beside the start: the model shift every
// candidate's search begins with, and the attempts it came from.
std::string ShiftPath(const std::string& reference_path) { return reference_path + ".shift.json"; }

}  // namespace

DemSimulator::StartOrFailure DemSimulator::PrepareStart(const std::string& name,
                                                        const std::string& path,
                                                        const kernel::TriaxialOptions& o,
                                                        int threads, const Logger& log) const {
  StartOrFailure entry;
  kernel::EngineOptions engine = o.engine;
  engine.threads = threads;
  const Clock::time_point start = Clock::now();
  const std::function<bool()> keep_going =
      options_.keep_going ? options_.keep_going : std::function<bool()>();
  long steps = 0;
  if (o.sample.method == kernel::PreparationMethod::kCompaction) {
    const kernel::PreparedSample made = kernel::MakeCompactionStart(
        o.sample, engine, o.wall_contact, o.confining_stress, o.servo, keep_going);
    entry.status = kernel::TriaxialStatusOf(made.status);
    if (made.status != kernel::PreparationStatus::kReady) {
      entry.message = "preparation: " + made.message;
      return entry;
    }
    steps += made.total_steps;
    entry.start.compaction_start = std::make_shared<const kernel::Packing>(made.packing);
  }
  const kernel::PreparedSample prepared =
      kernel::PrepareSample(o.sample, engine, ApproachContacts(o.sample), o.wall_contact,
                            o.confining_stress, o.servo, entry.start, keep_going);
  steps += prepared.total_steps;
  // Only the shift is wanted: an attempt that missed the target (or a target these contacts
  // cannot reach, where a candidate's may) measures it as well as one that met it.
  if (prepared.attempts.empty()) {
    entry.status = kernel::TriaxialStatusOf(prepared.status);
    if (entry.status == kernel::TriaxialStatus::kCompleted) {
      entry.status = kernel::TriaxialStatus::kUnreachablePorosity;
    }
    entry.message = "preparation: " + prepared.message;
    return entry;
  }
  const kernel::PreparationAttempt* closest = &prepared.attempts.front();
  json attempts = json::array();
  for (const kernel::PreparationAttempt& a : prepared.attempts) {
    if (std::fabs(a.porosity - o.sample.porosity) <
        std::fabs(closest->porosity - o.sample.porosity))
      closest = &a;
    attempts.push_back({{"friction", a.friction}, {"porosity_consolidated", a.porosity}});
  }
  const double mean_diameter = o.sample.radius_min + o.sample.radius_max;
  entry.start.porosity_shift =
      closest->porosity -
      kernel::PreparationPorosityModel(o.sample.method, closest->friction, o.confining_stress,
                                       o.sample.approach_normal_stiffness, mean_diameter);
  // The start first: a shift file on disk says both are there.
  if (entry.start.compaction_start && distributed::ThisThreadWritesOutputs()) {
    kernel::SavePacking(StartPath(path), *entry.start.compaction_start);
  }
  WriteFilesAtomically(
      {{ShiftPath(path),
        json{{"porosity_shift", entry.start.porosity_shift},
             {"approach_kn_N_per_m", o.sample.approach_normal_stiffness},
             {"attempts", attempts},
             {"status",
              prepared.status == kernel::PreparationStatus::kReady ? "ready" : prepared.message}}
                .dump(1) +
            "\n"}});
  entry.status = kernel::TriaxialStatus::kCompleted;
  if (log) {
    const std::size_t spheres = entry.start.compaction_start
                                    ? entry.start.compaction_start->radii.size()
                                    : prepared.packing.radii.size();
    log("start " + name + ": " + std::to_string(spheres) +
        " spheres; at the approach contacts preparation friction " +
        ProgressValue(closest->friction) + " gave porosity " + ProgressValue(closest->porosity) +
        " (target " + ProgressValue(o.sample.porosity) + "), model shift " +
        ProgressValue(entry.start.porosity_shift) + "; " + std::to_string(steps) + " steps, " +
        format::SecondsText(SecondsSince(start)));
  }
  return entry;
}

void DemSimulator::PrepareMissingStarts(const std::vector<kernel::TriaxialOptions>& conditions,
                                        const std::vector<std::size_t>& condition_of) {
  std::vector<std::string> names, paths;
  std::vector<const kernel::TriaxialOptions*> options;
  for (std::size_t c = 0; c < conditions.size(); ++c) {
    const std::string name = PackingKey(*job_, conditions[c], condition_of[c]);
    const fs::path path = fs::path(options_.packing_folder) / name;
    // Conditions differing only in drainage share a start: prepare it once.
    if (starts_.count(name) != 0 || fs::exists(ShiftPath(path.string())) ||
        std::find(names.begin(), names.end(), name) != names.end()) {
      continue;
    }
    names.push_back(name);
    paths.push_back(path.string());
    options.push_back(&conditions[c]);
  }
  if (names.empty()) return;
  CreateFolder(options_.packing_folder);
  // The cores a candidate's batch would use, shared among the preparations at hand.
  const BatchSplit batch = ResolveBatchSplit(options_.batch, job_->conditions.size());
  const int workers = std::min<int>(batch.workers, static_cast<int>(names.size()));
  const int threads = std::max(1, batch.workers * batch.threads_per_run / workers);
  std::mutex log_lock;
  Logger log;
  if (options_.log) {
    log = [&](const std::string& line) {
      std::lock_guard<std::mutex> guard(log_lock);
      options_.log(line);
    };
  }
  std::vector<StartOrFailure> prepared(names.size());
  if (distributed::Distributed()) {
    // Over the ranks of an MPI job: the rank that prepares a start writes its files, and tells
    // the others how it ended.
    distributed::DistributeTasks(
        names.size(), workers,
        [&](std::size_t k) {
          return EncodeStartOutcome(PrepareStart(names[k], paths[k], *options[k], threads, log));
        },
        [&](std::size_t k, const std::string& bytes) { prepared[k] = DecodeStartOutcome(bytes); },
        nullptr, {});
  } else {
    ForEachConcurrently(names.size(), workers, [&](std::size_t k) {
      prepared[k] = PrepareStart(names[k], paths[k], *options[k], threads, log);
    });
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    // A stop is not a property of the start: it is prepared again on resume. A start made is
    // read back from its files (StartFor), as a resumed job reads it: the files do not keep the
    // compaction start's shear springs, so the copy in memory sheared other bits than a resumed
    // job (a killed and resumed twin then took another path from its first new evaluation).
    if (prepared[k].status != kernel::TriaxialStatus::kStopped &&
        prepared[k].status != kernel::TriaxialStatus::kCompleted) {
      starts_[names[k]] = prepared[k];
    }
  }
}

DemSimulator::StartOrFailure DemSimulator::StartFor(std::size_t condition,
                                                    const kernel::TriaxialOptions& o) {
  const std::string name = PackingKey(*job_, o, condition);
  const auto found = starts_.find(name);
  if (found != starts_.end()) return found->second;
  StartOrFailure entry;
  const fs::path path = fs::path(options_.packing_folder) / name;
  if (!fs::exists(ShiftPath(path.string()))) {
    // Not prepared: the preparation was stopped.
    entry.status = kernel::TriaxialStatus::kStopped;
    entry.message = "preparation: stopped";
    return entry;
  }
  // Always the files' copies, so a fresh and a resumed job shear the very same bits.
  if (o.sample.method == kernel::PreparationMethod::kCompaction) {
    entry.start.compaction_start =
        std::make_shared<const kernel::Packing>(kernel::LoadPacking(StartPath(path.string())));
  }
  std::ifstream shift_in(ShiftPath(path.string()));
  entry.start.porosity_shift = json::parse(shift_in).at("porosity_shift").get<double>();
  starts_[name] = entry;
  return entry;
}

std::vector<SimulatedCondition> DemSimulator::operator()(const std::vector<double>& values,
                                                         double bond_shear_over_tensile,
                                                         std::uint64_t seed) {
  return Simulate(values, bond_shear_over_tensile, {seed}).front();
}

std::vector<std::vector<SimulatedCondition>> DemSimulator::Simulate(
    const std::vector<double>& values, double bond_shear_over_tensile,
    const std::vector<std::uint64_t>& seeds) {
  return SimulateCandidates({values}, bond_shear_over_tensile, seeds).front();
}

std::vector<std::vector<std::vector<SimulatedCondition>>> DemSimulator::SimulateCandidates(
    const std::vector<std::vector<double>>& candidates, double bond_shear_over_tensile,
    const std::vector<std::uint64_t>& seeds) {
  TRIAXCAL_CHECK(!seeds.empty());
  struct Group {  // one candidate on the packings of one seed
    const std::vector<double>* values;
    std::uint64_t seed;
  };
  std::vector<Group> groups;
  for (const std::vector<double>& values : candidates) {
    for (const std::uint64_t seed : seeds) groups.push_back({&values, seed});
  }
  const CalibrationJob& job = *job_;
  const std::size_t count = job.conditions.size();
  // Per group (index s: candidate-major, then seed), per condition in job order.
  std::vector<std::vector<SimulatedCondition>> out(groups.size(),
                                                   std::vector<SimulatedCondition>(count));
  std::vector<kernel::TriaxialOptions> conditions;
  std::vector<std::size_t> condition_of;
  for (const Group& g : groups) {
    for (std::size_t c = 0; c < count; ++c) {
      conditions.push_back(ConditionOptions(job, c, *g.values, bond_shear_over_tensile, g.seed));
      condition_of.push_back(c);
    }
  }
  PrepareMissingStarts(conditions, condition_of);
  std::vector<kernel::TriaxialOptions> runs;
  std::vector<std::size_t> run_condition, run_group;
  // Per run: the searched packing it starts from (null: it searches its own).
  std::vector<std::optional<SearchedPacking>> parents;
  // Per group: the steps spent remaking kept packings, counted in its first run.
  std::vector<long> reprepared_steps(groups.size(), 0);
  for (std::size_t i = 0; i < conditions.size(); ++i) {
    const std::size_t s = i / count, c = condition_of[i];
    const std::uint64_t seed = groups[s].seed;
    kernel::TriaxialOptions o = conditions[i];
    const StartOrFailure start = StartFor(c, o);
    if (start.status != kernel::TriaxialStatus::kCompleted) {
      out[s][c].result.status = start.status;
      out[s][c].result.message = start.message;
      continue;
    }
    // Without a near searched packing the run searches its own with this candidate's contacts
    // from the shared start, beginning where the nearest earlier search ended; with one, it
    // consolidates that packing with this candidate's contacts. Either way it refuses a
    // consolidated porosity outside the tolerance (kernel::RunTriaxialTest).
    o.preparation_start = start.start;
    if (const PackingPreparation* s = NearestLearnt(c, seed, o.contact.linear, true)) {
      o.preparation_start.earlier = s->preparation;
    }
    std::optional<SearchedPacking> parent;
    const PackingPreparation* nearest = NearestLearnt(c, seed, o.contact.linear, false);
    if (o.sample.auto_generation_friction && nearest != nullptr &&
        WithinReconsolidationReach(nearest->preparation.contact, o.contact.linear)) {
      parent = SearchedPackingOf(c, seed, o, *nearest, &reprepared_steps[s]);
      o.packing = parent->packing;
    }
    for (int k = 0; k < kForceSamples; ++k) {
      o.snapshot_strains.push_back(o.axial_strain_end * k / (kForceSamples - 1));
    }
    BondActivity* activity = &out[s][c].bonds;  // out is never resized below
    o.on_snapshot = [activity](const kernel::FieldSnapshot& s) { AddSnapshot(s, activity); };
    runs.push_back(std::move(o));
    run_condition.push_back(c);
    run_group.push_back(s);
    parents.push_back(parent);
  }
  // Longest first, as long as the previous candidate's runs took: the next candidate's are
  // about as long, and a batch of unequal runs started in condition order left a core idle.
  // Each searched packing is kept (slot k of `searched`) for the candidates that follow.
  std::vector<std::shared_ptr<const kernel::Packing>> searched(runs.size());
  // The batch's progress, reported as each run ends (on the root rank of an MPI job, where
  // runs are reported as they end; elsewhere they are reported all at once at the end).
  BatchProgressTracker progress(candidates.size());
  const auto batch_start = std::chrono::steady_clock::now();
  const bool report = options_.on_batch_progress && distributed::IsRoot();
  auto run_batch = [&](const std::vector<std::size_t>& which) {
    std::vector<kernel::TriaxialOptions> batch;
    std::vector<double> expected_seconds;
    for (const std::size_t k : which) {
      batch.push_back(runs[k]);
      std::shared_ptr<const kernel::Packing>* slot = &searched[k];
      batch.back().on_prepared = [slot](const kernel::Packing& p) {
        *slot = std::make_shared<const kernel::Packing>(p);
      };
      const std::size_t c = run_condition[k];
      expected_seconds.push_back(c < last_run_seconds_.size() ? last_run_seconds_[c] : 0.0);
      progress.Add(expected_seconds.back());
    }
    std::function<void(std::size_t, const kernel::TriaxialResult&)> on_done;
    if (report) {
      on_done = [&](std::size_t i, const kernel::TriaxialResult&) {
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - batch_start).count();
        options_.on_batch_progress(progress.RunEnded(expected_seconds[i], elapsed));
      };
    }
    // What the callbacks leave (the searched packing, the bond forces), for the ranks of an MPI
    // job that did not run the test.
    RunSideOutputs side;
    side.save = [&](std::size_t i) {
      const std::size_t k = which[i];
      distributed::ByteWriter w;
      const bool has_packing = searched[k] != nullptr;
      w(has_packing);
      if (has_packing) w(distributed::EncodePacking(*searched[k]));
      const BondActivity& a = out[run_group[k]][run_condition[k]].bonds;
      w(a.max_normal_force_N, a.max_shear_force_N, a.max_bond_tension_N, a.max_bond_shear_N);
      return w.Take();
    };
    side.load = [&](std::size_t i, const std::string& bytes) {
      const std::size_t k = which[i];
      distributed::ByteReader r(bytes);
      bool has_packing = false;
      r(has_packing);
      searched[k] = nullptr;
      if (has_packing) {
        std::string packing;
        r(packing);
        searched[k] = std::make_shared<const kernel::Packing>(distributed::DecodePacking(packing));
      }
      BondActivity& a = out[run_group[k]][run_condition[k]].bonds;
      r(a.max_normal_force_N, a.max_shear_force_N, a.max_bond_tension_N, a.max_bond_shear_N);
      r.ExpectEnd();
    };
    return RunTriaxialBatch(batch, options_.batch, on_done, options_.keep_going,
                            LongestFirst(expected_seconds), &side);
  };
  std::vector<std::size_t> all(runs.size());
  for (std::size_t k = 0; k < runs.size(); ++k) all[k] = k;
  std::vector<kernel::TriaxialResult> results = run_batch(all);
  // A packing consolidated with contacts other than its own settles to another porosity (softer
  // contacts, less friction: denser). Out of tolerance, the run searches its own packing after
  // all; the consolidation it tried counts in its preparation's cost.
  std::vector<std::size_t> again;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    if (parents[k] && results[k].status == kernel::TriaxialStatus::kUnreachablePorosity) {
      again.push_back(k);
      runs[k].packing = nullptr;
    }
  }
  if (!again.empty()) {
    const std::vector<kernel::TriaxialResult> searched_again = run_batch(again);
    for (std::size_t i = 0; i < again.size(); ++i) {
      const kernel::TriaxialResult& tried = results[again[i]];
      kernel::TriaxialResult r = searched_again[i];
      r.generation_steps += tried.consolidation_steps;
      r.preparation_wall_time_s += tried.wall_time_s;
      r.wall_time_s += tried.wall_time_s;
      results[again[i]] = std::move(r);
      parents[again[i]].reset();
    }
  }
  last_run_seconds_.resize(count, 0.0);
  for (std::size_t k = 0; k < results.size(); ++k) {
    const std::size_t c = run_condition[k], s = run_group[k];
    const std::uint64_t seed = groups[s].seed;
    kernel::TriaxialResult& r = results[k];
    if (k == 0 || run_group[k - 1] != s) {
      r.generation_steps += reprepared_steps[s];  // the cost of remaking kept packings
    }
    last_run_seconds_[c] = r.wall_time_s;
    SimulatedCondition& sim = out[s][c];
    sim.bonds.condition = job.conditions[c].name;
    sim.bonds.bonds_installed = r.bonds_installed;
    const bool held =
        r.porosity_tolerance > 0.0 &&
        std::fabs(r.porosity_consolidated - r.porosity_target) <= r.porosity_tolerance;
    const kernel::LinearContactParams& contact = runs[k].contact.linear;
    if (parents[k] && held) {
      sim.preparations.push_back({seed, contact, parents[k]->preparation, /*searched=*/false,
                                  parents[k]->porosity_target});
    } else if (held && searched[k]) {
      const kernel::EarlierPreparation e{contact, r.generation_friction, r.porosity_consolidated};
      const double target = runs[k].sample.porosity;
      sim.preparations.push_back({seed, contact, e, /*searched=*/true, target});
      KeepSearchedPacking(c, seed, e, target, searched[k]);
    }
    if (!r.curve.empty()) {
      sim.bonds.broken_tensile = r.curve.back().bonds_broken_tensile;
      sim.bonds.broken_shear = r.curve.back().bonds_broken_shear;
    }
    sim.result = std::move(r);
  }
  std::vector<std::vector<std::vector<SimulatedCondition>>> per_candidate(candidates.size());
  for (std::size_t s = 0; s < groups.size(); ++s) {
    per_candidate[s / seeds.size()].push_back(std::move(out[s]));
  }
  return per_candidate;
}

namespace {

// How far apart two contact parameters lie for the choice of an earlier packing: |ln(a / b)|,
// with values below 1e-3 taken as 1e-3 (a friction of 0 is as near 0.001 as it matters).
double ContactLogDistance(double a, double b) {
  return std::fabs(std::log(std::max(a, 1e-3) / std::max(b, 1e-3)));
}

// Per contact parameter a calibration varies, |ln ratio| between two contact sets: the normal
// and shear stiffness coefficients (kn and ks; Hertz-Mindlin's 4/3 E* and 8 G*), the sliding
// and the rolling friction.
std::array<double, 4> ContactLogDistances(const kernel::LinearContactParams& a,
                                          const kernel::LinearContactParams& b) {
  const kernel::StiffnessCoefficients ka = a.Coefficients(), kb = b.Coefficients();
  return {ContactLogDistance(ka.normal, kb.normal), ContactLogDistance(ka.shear, kb.shear),
          ContactLogDistance(a.friction, b.friction),
          ContactLogDistance(a.rolling_friction, b.rolling_friction)};
}

}  // namespace

bool WithinReconsolidationReach(const kernel::LinearContactParams& searched,
                                const kernel::LinearContactParams& candidate) {
  for (const double d : ContactLogDistances(searched, candidate)) {
    if (d > kReconsolidationReach) return false;
  }
  return true;
}

namespace {

// One contact set's keys of a preparation record, each name after `prefix`: kn, ks and
// friction, and each of the law's other parameters that differs from `law`'s (what ReadContact
// takes for a key left out).
void WriteContact(const std::string& prefix, const kernel::LinearContactParams& contact,
                  const kernel::LinearContactParams& law, json* record) {
  (*record)[prefix + "kn_N_per_m"] = contact.normal_stiffness;
  (*record)[prefix + "ks_N_per_m"] = contact.shear_stiffness;
  (*record)[prefix + "friction"] = contact.friction;
  if (contact.rolling_friction != law.rolling_friction) {
    (*record)[prefix + "rolling_friction"] = contact.rolling_friction;
  }
  if (contact.shear_modulus != law.shear_modulus) {
    (*record)[prefix + "shear_modulus_Pa"] = contact.shear_modulus;
  }
  if (contact.poisson_ratio != law.poisson_ratio) {
    (*record)[prefix + "poisson_ratio"] = contact.poisson_ratio;
  }
  if (contact.normal_exponent != law.normal_exponent) {
    (*record)[prefix + "normal_exponent"] = contact.normal_exponent;
  }
}

kernel::LinearContactParams ReadContact(const std::string& prefix, const json& record,
                                        const kernel::LinearContactParams& law) {
  kernel::LinearContactParams contact = law;
  contact.normal_stiffness = record.at(prefix + "kn_N_per_m").get<double>();
  contact.shear_stiffness = record.at(prefix + "ks_N_per_m").get<double>();
  contact.friction = record.at(prefix + "friction").get<double>();
  contact.rolling_friction = record.value(prefix + "rolling_friction", law.rolling_friction);
  contact.shear_modulus = record.value(prefix + "shear_modulus_Pa", law.shear_modulus);
  contact.poisson_ratio = record.value(prefix + "poisson_ratio", law.poisson_ratio);
  contact.normal_exponent = record.value(prefix + "normal_exponent", law.normal_exponent);
  return contact;
}

}  // namespace

json PreparationRecord(const PackingPreparation& p, const kernel::LinearContactParams& law) {
  json record = {{"packing_seed", p.packing_seed},
                 {"searched", p.searched},
                 {"generation_friction", p.preparation.friction},
                 {"porosity_consolidated", p.preparation.porosity}};
  WriteContact("run_", p.contact, law, &record);
  WriteContact("", p.preparation.contact, law, &record);
  if (std::isfinite(p.packing_porosity_target)) {
    record["packing_porosity_target"] = p.packing_porosity_target;
  }
  return record;
}

PackingPreparation PreparationFromRecord(const json& record,
                                         const kernel::LinearContactParams& law) {
  PackingPreparation p;
  p.packing_seed = record.at("packing_seed").get<std::uint64_t>();
  p.searched = record.at("searched").get<bool>();
  p.contact = ReadContact("run_", record, law);
  p.preparation.contact = ReadContact("", record, law);
  p.preparation.friction = record.at("generation_friction").get<double>();
  p.preparation.porosity = record.at("porosity_consolidated").get<double>();
  if (record.contains("packing_porosity_target")) {
    p.packing_porosity_target = record.at("packing_porosity_target").get<double>();
  }
  return p;
}

void DemSimulator::KeepSearchedPacking(std::size_t condition, std::uint64_t seed,
                                       const kernel::EarlierPreparation& preparation,
                                       double porosity_target,
                                       std::shared_ptr<const kernel::Packing> packing) {
  std::deque<SearchedPacking>& kept = searched_packings_[{condition, seed}];
  kept.push_back({preparation, porosity_target, std::move(packing)});
  if (kept.size() > kKeptSearchedPackings) kept.pop_front();
}

const DemSimulator::SearchedPacking& DemSimulator::SearchedPackingOf(
    std::size_t condition, std::uint64_t seed, const kernel::TriaxialOptions& o,
    const PackingPreparation& learnt, long* steps) {
  const kernel::EarlierPreparation& preparation = learnt.preparation;
  // A record from before the target was kept: the candidate's own target, as then.
  const double target = std::isfinite(learnt.packing_porosity_target)
                            ? learnt.packing_porosity_target
                            : o.sample.porosity;
  std::deque<SearchedPacking>& kept = searched_packings_[{condition, seed}];
  for (const SearchedPacking& k : kept) {
    if (kernel::SamePreparationContacts(k.preparation.contact, preparation.contact) &&
        k.preparation.friction == preparation.friction && k.porosity_target == target) {
      return k;
    }
  }
  // Not kept (a resumed job, or pushed out): made again, bit for bit, from the shared start of
  // the target it was searched for, with the contacts and the friction its search ended with.
  kernel::TriaxialOptions made_for = o;
  made_for.sample.porosity = target;
  made_for.sample.auto_generation_friction = false;
  made_for.sample.generation_friction = preparation.friction;
  kernel::PreparationStart start = o.preparation_start;
  if (target != o.sample.porosity) {
    const StartOrFailure own = StartFor(condition, made_for);
    if (own.status == kernel::TriaxialStatus::kCompleted) start = own.start;
  }
  start.earlier.reset();
  const kernel::PreparedSample made = kernel::PrepareSample(
      made_for.sample, o.engine, preparation.contact, o.wall_contact, o.confining_stress, o.servo,
      start, options_.keep_going ? options_.keep_going : std::function<bool()>());
  *steps += made.total_steps;
  KeepSearchedPacking(condition, seed, preparation, target,
                      std::make_shared<const kernel::Packing>(made.packing));
  return kept.back();
}

void DemSimulator::Learn(const json& payload) {
  const json conditions = payload.value("conditions", json::array());
  for (const json& condition : conditions) {
    const std::string name = condition.value("name", "");
    std::size_t c = 0;
    while (c < job_->conditions.size() && job_->conditions[c].name != name) ++c;
    if (c == job_->conditions.size()) continue;
    for (const json& k : condition.value("preparations", json::array())) {
      const PackingPreparation p = PreparationFromRecord(k, job_->simulation.base.contact.linear);
      learnt_[{c, p.packing_seed}].push_back({records_learnt_, p});
    }
  }
  ++records_learnt_;
}

const PackingPreparation* DemSimulator::NearestLearnt(std::size_t condition, std::uint64_t seed,
                                                      const kernel::LinearContactParams& contact,
                                                      bool searched_only) const {
  const auto found = learnt_.find({condition, seed});
  if (found == learnt_.end()) return nullptr;
  const PackingPreparation* nearest = nullptr;
  double nearest_distance = INFINITY;
  for (const auto& [record, p] : found->second) {
    if (horizon_ && record >= *horizon_) break;  // learnt in journal order
    if (searched_only && !p.searched) continue;
    double distance = 0.0;
    for (const double d : ContactLogDistances(p.contact, contact)) distance += d * d;
    if (distance <= nearest_distance) {  // the latest of equals
      nearest_distance = distance;
      nearest = &p;
    }
  }
  return nearest;
}

ConditionSimulator AsConditionSimulator(DemSimulator* simulator) {
  return ConditionSimulator(
      [simulator](const std::vector<double>& values, double ratio, std::uint64_t seed) {
        return (*simulator)(values, ratio, seed);
      },
      [simulator](const std::vector<std::vector<double>>& candidates, double ratio,
                  const std::vector<std::uint64_t>& seeds) {
        return simulator->SimulateCandidates(candidates, ratio, seeds);
      });
}

}  // namespace triaxcal::calibrate
