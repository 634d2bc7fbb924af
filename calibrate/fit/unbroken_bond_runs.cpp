#include "calibrate/fit/unbroken_bond_runs.h"

#include <algorithm>

namespace triaxcal::calibrate {

void UnbrokenBondRuns::Remember(int record, const std::vector<double>& values,
                                const std::vector<std::uint64_t>& seeds,
                                const std::vector<SimulatedCondition>& conditions) {
  if (bond_tensile_ >= values.size() || !(values[bond_tensile_] > 0.0)) return;
  for (const SimulatedCondition& c : conditions) {
    if (c.result.status != kernel::TriaxialStatus::kCompleted) return;
    // Summed over the packings the condition averages (AverageOverPackings).
    if (c.bonds.broken_tensile != 0 || c.bonds.broken_shear != 0) return;
  }
  kept_.push_back({record, values, seeds, conditions});
  if (kept_.size() > kKept) kept_.pop_front();
}

std::optional<UnbrokenBondRuns::Match> UnbrokenBondRuns::Find(
    const std::vector<double>& values, const std::vector<std::uint64_t>& seeds) const {
  for (auto k = kept_.rbegin(); k != kept_.rend(); ++k) {
    if (k->seeds != seeds || k->values.size() != values.size()) continue;
    bool repeats = values[bond_tensile_] >= k->values[bond_tensile_];
    // Every other value the same: the runs' options are then the same.
    for (std::size_t i = 0; repeats && i < values.size(); ++i) {
      repeats = i == bond_tensile_ || values[i] == k->values[i];
    }
    if (repeats) return Match{k->record, &k->conditions};
  }
  return std::nullopt;
}

std::vector<SimulatedCondition> RepeatedRuns(const std::vector<SimulatedCondition>& conditions) {
  std::vector<SimulatedCondition> out = conditions;
  for (SimulatedCondition& c : out) {
    kernel::TriaxialResult& r = c.result;
    r.preparation_attempts.clear();
    r.generation_steps = r.consolidation_steps = r.shear_steps = 0;
    r.wall_time_s = r.preparation_wall_time_s = r.consolidation_wall_time_s = r.shear_wall_time_s =
        0.0;
  }
  return out;
}

}  // namespace triaxcal::calibrate
