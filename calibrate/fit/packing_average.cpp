#include "calibrate/fit/packing_average.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

// The real-valued curve columns that interpolation and the mean over packings carry (the bond
// counts are integers: averaged apart and rounded).
using CurveColumn = double kernel::CurvePoint::*;
constexpr CurveColumn kAveragedColumns[] = {&kernel::CurvePoint::axial_stress,
                                            &kernel::CurvePoint::radial_stress,
                                            &kernel::CurvePoint::deviator,
                                            &kernel::CurvePoint::mean_effective,
                                            &kernel::CurvePoint::volumetric_strain,
                                            &kernel::CurvePoint::excess_pore_pressure,
                                            &kernel::CurvePoint::coordination_number,
                                            &kernel::CurvePoint::porosity,
                                            &kernel::CurvePoint::inertial_number,
                                            &kernel::CurvePoint::force_ratio,
                                            &kernel::CurvePoint::bond_max_tension,
                                            &kernel::CurvePoint::bond_max_shear};

// Linear interpolation of the curve's rows at axial strain e (within its range), every column.
kernel::CurvePoint CurveAt(const std::vector<kernel::CurvePoint>& curve, double e) {
  std::size_t hi = 1;
  while (hi + 1 < curve.size() && curve[hi].axial_strain < e) ++hi;
  const kernel::CurvePoint& a = curve[hi - 1];
  const kernel::CurvePoint& b = curve[hi];
  const double span = b.axial_strain - a.axial_strain;
  const double t = span > 0.0 ? std::min(std::max((e - a.axial_strain) / span, 0.0), 1.0) : 0.0;
  kernel::CurvePoint p = t < 0.5 ? a : b;
  p.axial_strain = e;
  for (const CurveColumn column : kAveragedColumns) {
    p.*column = a.*column + t * (b.*column - a.*column);
  }
  return p;
}

}  // namespace

std::vector<SimulatedCondition> AverageOverPackings(
    const std::vector<std::vector<SimulatedCondition>>& per_packing) {
  TRIAXCAL_CHECK(!per_packing.empty());
  if (per_packing.size() == 1) return per_packing.front();
  const std::size_t count = per_packing.front().size();
  const double n = static_cast<double>(per_packing.size());
  std::vector<SimulatedCondition> out(count);
  for (std::size_t c = 0; c < count; ++c) {
    // Every packing's, failed or not: what later candidates learn from.
    std::vector<PackingPreparation> preparations;
    for (const std::vector<SimulatedCondition>& packing : per_packing) {
      TRIAXCAL_CHECK(packing.size() == count);
      preparations.insert(preparations.end(), packing[c].preparations.begin(),
                          packing[c].preparations.end());
    }
    const SimulatedCondition* failed = nullptr;
    for (const std::vector<SimulatedCondition>& packing : per_packing) {
      TRIAXCAL_CHECK(packing.size() == count);
      const kernel::TriaxialResult& r = packing[c].result;
      if (r.status != kernel::TriaxialStatus::kCompleted || r.curve.size() < 2) {
        failed = &packing[c];
        break;
      }
    }
    if (failed != nullptr) {
      out[c] = *failed;
      out[c].preparations = preparations;
      continue;
    }
    const SimulatedCondition& first = per_packing.front()[c];
    SimulatedCondition& mean = out[c];
    mean = first;
    double end = std::numeric_limits<double>::infinity();
    for (const std::vector<SimulatedCondition>& packing : per_packing) {
      end = std::min(end, packing[c].result.curve.back().axial_strain);
    }
    // The mean row at strain e, given the first packing's row there.
    auto mean_row = [&](kernel::CurvePoint sum, double e) {
      double intact = static_cast<double>(sum.bonds_intact);
      double tensile = static_cast<double>(sum.bonds_broken_tensile);
      double shear = static_cast<double>(sum.bonds_broken_shear);
      for (std::size_t k = 1; k < per_packing.size(); ++k) {
        const kernel::CurvePoint p = CurveAt(per_packing[k][c].result.curve, e);
        for (const CurveColumn column : kAveragedColumns) sum.*column += p.*column;
        intact += static_cast<double>(p.bonds_intact);
        tensile += static_cast<double>(p.bonds_broken_tensile);
        shear += static_cast<double>(p.bonds_broken_shear);
      }
      for (const CurveColumn column : kAveragedColumns) sum.*column /= n;
      // Bond counts on the curve: the mean sample's, rounded.
      sum.bonds_intact = std::lround(intact / n);
      sum.bonds_broken_tensile = std::lround(tensile / n);
      sum.bonds_broken_shear = std::lround(shear / n);
      return sum;
    };
    mean.result.curve.clear();
    for (const kernel::CurvePoint& row : first.result.curve) {
      if (row.axial_strain > end) {
        // Every run stops at the first step at or past the end strain, so the curves end a
        // hair apart (8.00001 % and 8.00004 %): the last mean row is at the shortest end, not
        // dropped, or the mean would stop one output interval short of every run.
        if (mean.result.curve.back().axial_strain < end) {
          mean.result.curve.push_back(mean_row(CurveAt(first.result.curve, end), end));
        }
        break;
      }
      mean.result.curve.push_back(mean_row(row, row.axial_strain));
    }
    // Totals over the packings (the bond diagnosis counts every bond of every sample).
    mean.bonds = first.bonds;
    mean.result.porosity_consolidated = 0.0;
    double particles = 0.0;
    for (std::size_t k = 0; k < per_packing.size(); ++k) {
      const SimulatedCondition& s = per_packing[k][c];
      mean.result.porosity_consolidated += s.result.porosity_consolidated / n;
      particles += static_cast<double>(s.result.particles) / n;
      if (k == 0) continue;
      if (s.result.time_step_over_limit > mean.result.time_step_over_limit) {  // nearest its limit
        mean.result.time_step = s.result.time_step;
        mean.result.time_step_limit = s.result.time_step_limit;
        mean.result.time_step_over_limit = s.result.time_step_over_limit;
      }
      mean.bonds.bonds_installed += s.bonds.bonds_installed;
      mean.bonds.broken_tensile += s.bonds.broken_tensile;
      mean.bonds.broken_shear += s.bonds.broken_shear;
      mean.bonds.max_bond_tension_N =
          std::max(mean.bonds.max_bond_tension_N, s.bonds.max_bond_tension_N);
      mean.bonds.max_bond_shear_N = std::max(mean.bonds.max_bond_shear_N, s.bonds.max_bond_shear_N);
      mean.bonds.max_normal_force_N =
          std::max(mean.bonds.max_normal_force_N, s.bonds.max_normal_force_N);
      mean.bonds.max_shear_force_N =
          std::max(mean.bonds.max_shear_force_N, s.bonds.max_shear_force_N);
      mean.result.bonds_installed += s.result.bonds_installed;
      mean.result.shear_steps += s.result.shear_steps;
      mean.result.generation_steps += s.result.generation_steps;
      mean.result.consolidation_steps += s.result.consolidation_steps;
      mean.result.preparation_attempts.insert(mean.result.preparation_attempts.end(),
                                              s.result.preparation_attempts.begin(),
                                              s.result.preparation_attempts.end());
      mean.result.wall_time_s += s.result.wall_time_s;
      mean.result.preparation_wall_time_s += s.result.preparation_wall_time_s;
      mean.result.consolidation_wall_time_s += s.result.consolidation_wall_time_s;
      mean.result.shear_wall_time_s += s.result.shear_wall_time_s;
    }
    mean.result.particles = static_cast<decltype(mean.result.particles)>(std::lround(particles));
    mean.preparations = preparations;
  }
  return out;
}

namespace {

// A packing's runs as a simulator returned them: one per condition; a run stopped because the
// stop was asked for ends the evaluation (CalibrationInterrupted), unjournaled.
void CheckPacking(const std::vector<SimulatedCondition>& packing, const CalibrationJob& job,
                  const std::function<bool()>& stopping) {
  TRIAXCAL_CHECK(packing.size() == job.conditions.size());
  for (const SimulatedCondition& sim : packing) {
    if (sim.result.status == kernel::TriaxialStatus::kStopped && stopping()) {
      throw CalibrationInterrupted();
    }
  }
}

}  // namespace

std::vector<SimulatedCondition> SimulateOverPackings(const ConditionSimulator& simulate,
                                                     const CalibrationJob& job,
                                                     const std::vector<double>& values,
                                                     double bond_shear_over_tensile,
                                                     const std::vector<std::uint64_t>& seeds,
                                                     const std::function<bool()>& stop_requested) {
  if (simulate.several() && seeds.size() > 1) {
    // Every packing's runs in one batch: more runs at once for the cores and ranks.
    return SimulateCandidatesOverPackings(simulate, job, {values}, bond_shear_over_tensile, seeds,
                                          stop_requested)
        .front();
  }
  const std::function<bool()> stopping = [&] { return stop_requested && stop_requested(); };
  std::vector<std::vector<SimulatedCondition>> per_packing;
  for (const std::uint64_t seed : seeds) {
    if (stopping()) throw CalibrationInterrupted();
    per_packing.push_back(simulate(values, bond_shear_over_tensile, seed));
    CheckPacking(per_packing.back(), job, stopping);
  }
  return AverageOverPackings(per_packing);
}

std::vector<std::vector<SimulatedCondition>> SimulateCandidatesOverPackings(
    const ConditionSimulator& simulate, const CalibrationJob& job,
    const std::vector<std::vector<double>>& candidates, double bond_shear_over_tensile,
    const std::vector<std::uint64_t>& seeds, const std::function<bool()>& stop_requested) {
  std::vector<std::vector<SimulatedCondition>> out;
  if (!simulate.several()) {
    for (const std::vector<double>& values : candidates) {
      out.push_back(SimulateOverPackings(simulate, job, values, bond_shear_over_tensile, seeds,
                                         stop_requested));
    }
    return out;
  }
  const std::function<bool()> stopping = [&] { return stop_requested && stop_requested(); };
  if (stopping()) throw CalibrationInterrupted();
  const std::vector<std::vector<std::vector<SimulatedCondition>>> all =
      simulate.several()(candidates, bond_shear_over_tensile, seeds);
  TRIAXCAL_CHECK(all.size() == candidates.size());
  for (const std::vector<std::vector<SimulatedCondition>>& per_packing : all) {
    TRIAXCAL_CHECK(per_packing.size() == seeds.size());
    for (const std::vector<SimulatedCondition>& packing : per_packing) {
      CheckPacking(packing, job, stopping);
    }
    out.push_back(AverageOverPackings(per_packing));
  }
  return out;
}

std::vector<std::vector<SimulatedCondition>> SimulateOnEachPacking(
    const ConditionSimulator& simulate, const CalibrationJob& job,
    const std::vector<double>& values, double bond_shear_over_tensile,
    const std::vector<std::uint64_t>& seeds, const std::function<bool()>& stop_requested) {
  std::vector<std::vector<SimulatedCondition>> out;
  if (!simulate.several() || seeds.size() < 2) {
    for (const std::uint64_t seed : seeds) {
      out.push_back(SimulateOverPackings(simulate, job, values, bond_shear_over_tensile, {seed},
                                         stop_requested));
    }
    return out;
  }
  const std::function<bool()> stopping = [&] { return stop_requested && stop_requested(); };
  if (stopping()) throw CalibrationInterrupted();
  const std::vector<std::vector<std::vector<SimulatedCondition>>> all =
      simulate.several()({values}, bond_shear_over_tensile, seeds);
  TRIAXCAL_CHECK(all.size() == 1 && all.front().size() == seeds.size());
  for (const std::vector<SimulatedCondition>& packing : all.front()) {
    CheckPacking(packing, job, stopping);
    out.push_back(AverageOverPackings({packing}));  // one packing: unchanged
  }
  return out;
}

}  // namespace triaxcal::calibrate
