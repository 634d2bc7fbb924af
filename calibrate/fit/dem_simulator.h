// The simulator of a real calibration and its packing cache: how each candidate's runs get a
// packing at its porosity target without preparing every packing from scratch.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "calibrate/evaluation.h"
#include "calibrate/fit/batch_progress.h"
#include "calibrate/fit/calibration_config.h"
#include "calibrate/fit/simulated_condition.h"
#include "kernel/protocol/sample_preparation.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {

// Contact forces are sampled at this many evenly spaced axial strains of each test (start and end
// included) for the bond diagnosis: the largest force seen is then within a few % of strain of
// the peak state, and each sample costs one pass over the contacts.
inline constexpr int kForceSamples = 11;

// How far a candidate's contacts may lie from a searched packing's for the candidate to
// consolidate that packing instead of searching its own: |ln(ratio)| of the normal and shear
// stiffness coefficients (kn and ks; Hertz-Mindlin's 4/3 E* and 8 G*), the friction and the
// rolling friction each at most this (DemSimulator). The porosity decides in the end: a packing
// that settles outside the tolerance is searched after all.
inline constexpr double kReconsolidationReach = 0.25;
bool WithinReconsolidationReach(const kernel::LinearContactParams& searched,
                                const kernel::LinearContactParams& candidate);

// A preparation as its journal record (each condition's "preparations") and back
// (DemSimulator::Learn): the packing seed, whether it was searched, the run's contacts (keys
// "run_...") and the packing's, the preparation friction and porosity, and the porosity target
// the packing was searched for ("packing_porosity_target"; absent from older records). Of each
// contact set kn, ks and friction always, the law's other parameters (rolling friction, G in Pa
// so that it reads back bit for bit, nu) where they differ from `law`, the job's, which the
// reader takes for a key left out (a linear job's records have none of them).
nlohmann::json PreparationRecord(const PackingPreparation& preparation,
                                 const kernel::LinearContactParams& law);
PackingPreparation PreparationFromRecord(const nlohmann::json& record,
                                         const kernel::LinearContactParams& law);

struct DemSimulatorOptions {
  // How a candidate's batch uses the cores (calibrate/evaluation.h). Missing packings are
  // prepared with the same split, as many at once as runs would be.
  BatchOptions batch;
  // Where packings are stored; created if missing.
  std::string packing_folder;
  // Polled by the runs; false stops them (status kStopped). May be empty.
  std::function<bool()> keep_going;
  // Progress messages (packing prepared), never two at once. May be empty.
  std::function<void(const std::string&)> log;
  // Called each time a run of a batch ends (calibrate/fit/batch_progress.h), never two at once;
  // a batch is what one call of the operators below simulates. May be empty.
  std::function<void(const BatchProgress&)> on_batch_progress;
};

// The simulator of a real calibration. Each candidate's runs are consolidated with that
// candidate's contacts and held to their porosity target within
// simulation.sample.porosity_tolerance whatever the candidate's stiffness and friction (a
// condition out of it fails with its reason). What every candidate shares, per condition and
// packing seed, is made once, saved in the packing folder and reused (common random numbers):
// the compaction's start (the cloud compacted to near its target, kernel::MakeCompactionStart)
// and what a reference preparation from it at the approach contacts measured: the shift of the
// porosity model that every candidate's density search starts from (kept beside the start as
// <name>.shift.json; a target those contacts cannot reach still measures it).
//
// Where a candidate's packing comes from. A journaled candidate whose contacts lie within
// kReconsolidationReach of this one's hands over its searched packing: this candidate
// consolidates it with its own contacts (a few hundred steps instead of a search), so that
// neighbours (a Jacobian's finite differences, a short step) shear the same spheres and differ
// by their parameters, not by a new packing. If it settles outside the tolerance, or no
// searched packing is near, the candidate searches its own, starting where the nearest
// journaled search ended. Searched packings are kept in memory (kKeptSearchedPackings per
// condition and seed) and, when not kept (a resumed job), made again bit for bit from the
// shared start with the friction the journal records.
// The conditions of a candidate run in one RunTriaxialBatch; contact forces are sampled at
// kForceSamples strains per test.
class DemSimulator {
 public:
  DemSimulator(const CalibrationJob& job, DemSimulatorOptions options);
  std::vector<SimulatedCondition> operator()(const std::vector<double>& values,
                                             double bond_shear_over_tensile, std::uint64_t seed);
  // The same on the packings of several seeds at once: every condition of every seed in one
  // batch (what an MPI job spreads over its ranks: the Table 2 twin's 6 conditions x 2 packings
  // are 12 runs at once, not 6 twice). Per seed, the very results of operator().
  std::vector<std::vector<SimulatedCondition>> Simulate(const std::vector<double>& values,
                                                        double bond_shear_over_tensile,
                                                        const std::vector<std::uint64_t>& seeds);
  // And several candidates at once (per candidate, per seed): the finite-difference points of
  // a Jacobian or of the identifiability step in one batch. Each candidate is planned from what
  // was learnt before the call, as the first of a sequence would be (DemSimulator::Learn).
  std::vector<std::vector<std::vector<SimulatedCondition>>> SimulateCandidates(
      const std::vector<std::vector<double>>& candidates, double bond_shear_over_tensile,
      const std::vector<std::uint64_t>& seeds);
  // Learns which searched packing each run of a journaled evaluation sheared and where its
  // search ended (the payload's conditions[].preparations). A later candidate takes the
  // searched packing of the nearest journaled candidate in contacts (log kn, log ks, log
  // friction; the latest of equals) if it lies within kReconsolidationReach, so that a
  // Jacobian's neighbours and a bond-only difference shear what their centre sheared; a
  // search starts from where the nearest search ended. On the Table 2 twin, with every
  // candidate searching, that start cut the attempts per packing from 2.42 at the first
  // candidate to 1.48 over the next 36; the same contacts remake the same packing.
  void Learn(const nlohmann::json& payload);
  // Plans what follows from the first `records` records learnt only, as it was planned when they
  // were all the journal held; nullopt (the default): from every record learnt. An evaluation
  // simulated again with the records before it (the first of its batch) takes the very
  // packings it took, whatever was journaled since: a later record with the same contacts (a
  // porosity's finite difference, whose packing was searched for another target) would be the
  // nearest and hand it its packing instead.
  void PlanAsOf(std::optional<std::size_t> records) { horizon_ = records; }

  // A condition's shared start, or why it could not be made.
  struct StartOrFailure {
    kernel::PreparationStart start;
    kernel::TriaxialStatus status = kernel::TriaxialStatus::kCompleted;
    std::string message;
  };

 private:
  // Prepares and saves the shared starts of these conditions that are neither remembered nor on
  // disk, several at once (each is the same whatever the split).
  // condition_of[i] is the job's condition conditions[i] belongs to.
  void PrepareMissingStarts(const std::vector<kernel::TriaxialOptions>& conditions,
                            const std::vector<std::size_t>& condition_of);
  using Logger = std::function<void(const std::string&)>;
  // Makes one condition's compaction start (saved as `path` + ".start") and its model shift
  // (`path` + ".shift.json"); remembers nothing (runs on a worker thread; `log` must be safe to
  // call from it).
  StartOrFailure PrepareStart(const std::string& name, const std::string& path,
                              const kernel::TriaxialOptions& options, int threads,
                              const Logger& log) const;
  // Of the journaled runs of this condition and packing seed (Learn), the one nearest these
  // contacts, among all or among those that searched their own packing; null if none.
  const PackingPreparation* NearestLearnt(std::size_t condition, std::uint64_t seed,
                                          const kernel::LinearContactParams& contact,
                                          bool searched_only) const;
  // The condition's shared start: remembered, else loaded from disk (prepared before).
  StartOrFailure StartFor(std::size_t condition, const kernel::TriaxialOptions& options);

  const CalibrationJob* job_;
  DemSimulatorOptions options_;
  std::map<std::string, StartOrFailure> starts_;  // by reference packing file name
  struct SearchedPacking {
    kernel::EarlierPreparation preparation;
    double porosity_target = 0.0;                    // the target it was searched for
    std::shared_ptr<const kernel::Packing> packing;  // as the search made it, not consolidated
  };
  static constexpr std::size_t kKeptSearchedPackings = 4;
  void KeepSearchedPacking(std::size_t condition, std::uint64_t seed,
                           const kernel::EarlierPreparation& preparation, double porosity_target,
                           std::shared_ptr<const kernel::Packing> packing);
  // The searched packing `learnt` describes (its preparation and the target it was searched
  // for): kept, else made again from that target's shared start (its steps added to `steps`).
  const SearchedPacking& SearchedPackingOf(std::size_t condition, std::uint64_t seed,
                                           const kernel::TriaxialOptions& options,
                                           const PackingPreparation& learnt, long* steps);
  std::map<std::pair<std::size_t, std::uint64_t>, std::deque<SearchedPacking>> searched_packings_;
  // The journaled preparations, by condition and packing seed, in journal order.
  // Each with the number of the record it came from (0, 1, ...: Learn's calls).
  std::map<std::pair<std::size_t, std::uint64_t>,
           std::vector<std::pair<std::size_t, PackingPreparation>>>
      learnt_;
  std::size_t records_learnt_ = 0;
  std::optional<std::size_t> horizon_;  // PlanAsOf
  // Each condition's run time in the last call, s (0 = none yet): the next call's start order.
  std::vector<double> last_run_seconds_;
};

// A ConditionSimulator bound to a DemSimulator (which must outlive it).
ConditionSimulator AsConditionSimulator(DemSimulator* simulator);

}  // namespace triaxcal::calibrate
