#include "calibrate/fit/porosity_steps.h"

#include <algorithm>
#include <cmath>

namespace triaxcal::calibrate {

std::vector<double> PorosityDifferenceSteps(const CalibrationJob& job) {
  const ParameterSpace& space = job.parameters;
  std::vector<double> steps(space.dimension(), 0.0);
  const double porosity_step =
      job.porosity_step_tolerances * job.simulation.base.sample.porosity_tolerance;
  if (porosity_step <= 0.0) return steps;
  double largest_distance = 0.0;  // max |x - reference| over the conditions of a density map
  if (job.density_map) {
    for (const ConditionSpec& condition : job.conditions) {
      largest_distance = std::max(
          largest_distance, std::fabs(condition.density_variable - job.density_map->reference));
    }
  }
  for (std::size_t j = 0; j < space.dimension(); ++j) {
    const ParameterSpec& spec = space.parameters()[space.free()[j]];
    if (spec.kind == ParameterKind::kPorosity) {
      steps[j] = porosity_step;
    } else if (spec.kind == ParameterKind::kPorositySlope && largest_distance > 0.0) {
      steps[j] = porosity_step / largest_distance;
    }
  }
  return steps;
}

std::vector<double> UnitDifferenceSteps(const ParameterSpace& space,
                                        const std::vector<double>& steps) {
  std::vector<double> unit(steps.size(), 0.0);
  for (std::size_t j = 0; j < steps.size(); ++j) {
    if (steps[j] <= 0.0) continue;
    const ParameterSpec& spec = space.parameters()[space.free()[j]];
    const double width =
        spec.log_scale ? std::log(spec.upper / spec.lower) : spec.upper - spec.lower;
    const double move = spec.log_scale ? std::log1p(steps[j] / spec.upper) : steps[j];
    unit[j] = std::min(0.5, move / width);
  }
  return unit;
}

}  // namespace triaxcal::calibrate
