// What a calibration's simulator gives for one candidate: per condition, the run, its bond
// activity and where each packing's preparation ended; and the simulator's signature, which the
// calibration loop, the synthetic references and the packing average share.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <utility>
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
  // The porosity target that searched packing was made for: its shared start and its sphere
  // count follow from it, so a packing made again must use it. NaN in records written before it
  // was kept (those remake with the candidate's own target).
  double packing_porosity_target = std::numeric_limits<double>::quiet_NaN();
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
using OnePackingSimulator = std::function<std::vector<SimulatedCondition>(
    const std::vector<double>& values, double bond_shear_over_tensile, std::uint64_t seed)>;
// The same for several candidates on the packings of several seeds at once (per candidate, per
// seed, what OnePackingSimulator gives it), so that their runs share one batch.
using PackingsSimulator = std::function<std::vector<std::vector<std::vector<SimulatedCondition>>>(
    const std::vector<std::vector<double>>& candidates, double bond_shear_over_tensile,
    const std::vector<std::uint64_t>& seeds)>;

// What the calibration loop, the synthetic references and the packing average call: one
// packing at a time, and, where the simulator has it, several at once.
class ConditionSimulator {
 public:
  template <class F,
            class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, ConditionSimulator> &&
                                     std::is_constructible_v<OnePackingSimulator, F>>>
  ConditionSimulator(F one) : one_(std::move(one)) {}  // NOLINT: a plain callable converts
  ConditionSimulator(OnePackingSimulator one, PackingsSimulator several)
      : one_(std::move(one)), several_(std::move(several)) {}

  std::vector<SimulatedCondition> operator()(const std::vector<double>& values,
                                             double bond_shear_over_tensile,
                                             std::uint64_t seed) const {
    return one_(values, bond_shear_over_tensile, seed);
  }
  // Empty when the simulator has no batch over candidates and seeds.
  const PackingsSimulator& several() const { return several_; }

 private:
  OnePackingSimulator one_;
  PackingsSimulator several_;
};

// Thrown out of the objective when the stop flag was raised while an evaluation ran: the
// evaluation is then not journaled (it would otherwise count as a failure) and is recomputed on
// resume.
class CalibrationInterrupted : public std::runtime_error {
 public:
  CalibrationInterrupted() : std::runtime_error("calibration stopped on request") {}
};

}  // namespace triaxcal::calibrate
