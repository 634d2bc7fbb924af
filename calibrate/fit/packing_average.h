// A candidate's response as the mean over several packings (common random numbers over a set of
// seeds): the curves averaged row by row, the costs summed.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "calibrate/fit/calibration_config.h"
#include "calibrate/fit/simulated_condition.h"

namespace triaxcal::calibrate {

// The mean response of one candidate over several packings: per condition, the curves of every
// packing (same order in each element of `per_packing`) averaged row by row at the first
// packing's strains (the others interpolated linearly there; the mean ends at the shortest
// curve's end strain, with a last row interpolated there), every curve column alike; bond
// counts, steps (preparation, consolidation, shear), preparation attempts and wall times summed
// (what the candidate cost), the largest forces the largest of any packing, consolidated
// porosities and particle counts averaged; the other run facts (generated porosity, porosity
// target and tolerance) are the first packing's; the time step, its limit and their ratio are
// those of the packing whose step is nearest its limit. A
// condition any of whose packings did not complete takes that packing's result (its failure).
// One packing is returned unchanged.
std::vector<SimulatedCondition> AverageOverPackings(
    const std::vector<std::vector<SimulatedCondition>>& per_packing);

// One parameter set simulated on the packing of each seed and averaged (AverageOverPackings).
// `stop_requested` (may be empty) is asked before each packing: when it says stop, or a run
// stopped because it did, this throws CalibrationInterrupted.
std::vector<SimulatedCondition> SimulateOverPackings(const ConditionSimulator& simulate,
                                                     const CalibrationJob& job,
                                                     const std::vector<double>& values,
                                                     double bond_shear_over_tensile,
                                                     const std::vector<std::uint64_t>& seeds,
                                                     const std::function<bool()>& stop_requested);

// One parameter set simulated on the packing of each seed, each packing apart: per seed what
// SimulateOverPackings gives for that seed alone, in one batch where the simulator has one (the
// identifiability step's sample-scatter packings).
std::vector<std::vector<SimulatedCondition>> SimulateOnEachPacking(
    const ConditionSimulator& simulate, const CalibrationJob& job,
    const std::vector<double>& values, double bond_shear_over_tensile,
    const std::vector<std::uint64_t>& seeds, const std::function<bool()>& stop_requested);

// The same for several parameter sets, in one batch where the simulator has one
// (ConditionSimulator::several), one after another where it has not.
std::vector<std::vector<SimulatedCondition>> SimulateCandidatesOverPackings(
    const ConditionSimulator& simulate, const CalibrationJob& job,
    const std::vector<std::vector<double>>& candidates, double bond_shear_over_tensile,
    const std::vector<std::uint64_t>& seeds, const std::function<bool()>& stop_requested);

}  // namespace triaxcal::calibrate
