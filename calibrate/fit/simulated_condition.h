// What a calibration's simulator gives for one candidate: per condition, the run, its bond
// activity and where each packing's preparation ended; and the simulator's signature, which the
// calibration loop, the synthetic references and the packing average share.
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <vector>

#include "calibrate/fit/identifiability.h"
#include "kernel/protocol/sample_preparation.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {

// Where one packing's density search ended: the contacts it prepared with, the preparation
// friction it ended with and the porosity that gave (within its tolerance).
struct PackingPreparation {
  std::uint64_t packing_seed = 0;
  // The contacts the candidate's run used.
  kernel::LinearContactParams contact;
  // The searched packing it sheared (consolidated with `contact`): its own search's end, or,
  // when `searched` is false, a near earlier candidate's (DemSimulator).
  kernel::EarlierPreparation preparation;
  bool searched = true;
};

// What one condition of one candidate gave.
struct SimulatedCondition {
  kernel::TriaxialResult result;  // with its curve
  BondActivity bonds;             // bond counts and the largest forces of the sampled states
  // One per packing whose preparation met its porosity (journaled: a later candidate's search
  // starts from the nearest, DemSimulator::Learn).
  std::vector<PackingPreparation> preparations;
};

// Simulates every condition of the job, in job order, at the physical parameter values `values`
// (CalibrationJob::parameters order) with packings of `seed`. Physics failures are statuses in
// the results, never exceptions.
using ConditionSimulator = std::function<std::vector<SimulatedCondition>(
    const std::vector<double>& values, double bond_shear_over_tensile, std::uint64_t seed)>;

// Thrown out of the objective when the stop flag was raised while an evaluation ran: the
// evaluation is then not journaled (it would otherwise count as a failure) and is recomputed on
// resume.
class CalibrationInterrupted : public std::runtime_error {
 public:
  CalibrationInterrupted() : std::runtime_error("calibration stopped on request") {}
};

}  // namespace triaxcal::calibrate
