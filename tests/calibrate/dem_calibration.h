// A calibration on the real DEM simulator, wired as `triaxcal calibrate` wires it (the simulator
// learns every journal record; its batches over candidates and packings go to the cores), for
// the tests that compare whole calibrations bit for bit (batched_candidates_test,
// unbroken_bond_runs_test).
//
// Header-only: every test file is its own translation unit of the one test binary.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "calibrate/fit/calibration.h"
#include "calibrate/fit/calibration_config.h"
#include "calibrate/fit/dem_simulator.h"

namespace triaxcal::calibrate::testing {

// Calibrates `job` into `out` (created) with 2 single-threaded runs at a time. `batched` false
// gives the simulator no batch over candidates and packings (one candidate on one packing at a
// time); `batches` (if not null) counts the batches of more than one candidate, or of the
// scatter packings (seeds other than the job's packing seeds), the simulator ran.
inline CalibrationResult CalibrateWithDem(const CalibrationJob& job,
                                          const std::filesystem::path& out, bool batched = true,
                                          int* batches = nullptr) {
  std::filesystem::create_directories(out);
  DemSimulatorOptions sim;
  sim.batch.workers = 2;
  sim.batch.threads_per_run = 1;
  sim.packing_folder = (out / "packings").string();
  DemSimulator simulator(job, sim);
  CalibrationOptions options;
  options.out_dir = out.string();
  options.on_record = [&simulator](const nlohmann::json& payload) { simulator.Learn(payload); };
  options.plan_as_of = [&simulator](std::optional<std::size_t> n) { simulator.PlanAsOf(n); };
  const OnePackingSimulator one = [&simulator](const std::vector<double>& values, double ratio,
                                               std::uint64_t seed) {
    return simulator(values, ratio, seed);
  };
  const ConditionSimulator one_at_a_time(one);
  const ConditionSimulator together(
      one, [&simulator, &job, batches](const std::vector<std::vector<double>>& candidates,
                                       double ratio, const std::vector<std::uint64_t>& seeds) {
        const bool scatter = seeds != job.packing_seeds && seeds.size() > 1;
        if (batches != nullptr && (candidates.size() > 1 || scatter)) ++*batches;
        return simulator.SimulateCandidates(candidates, ratio, seeds);
      });
  return RunCalibration(job, batched ? together : one_at_a_time, options);
}

}  // namespace triaxcal::calibrate::testing
