#include "calibrate/fit/parameter_space.h"

#include <algorithm>
#include <cmath>

#include "calibrate/job/config.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

double Scale(const ParameterSpec& p, double value) { return p.log_scale ? std::log(value) : value; }

double Unscale(const ParameterSpec& p, double scaled) {
  return p.log_scale ? std::exp(scaled) : scaled;
}

// The physical range a parameter of this kind may take at all: the range its job key has
// (calibrate/job/config.h), so that no candidate is a job `triaxcal run` would refuse.
void CheckPhysical(const ParameterSpec& p, const std::string& key, double value) {
  switch (p.kind) {
    case ParameterKind::kFriction:
    case ParameterKind::kRollingFriction:
      RequireWithin(key, value, kFrictionRange);
      break;
    case ParameterKind::kNormalStiffness:
      RequireWithin(key, value, kNormalStiffnessRangeNPerM);
      break;
    case ParameterKind::kStiffnessRatio:
      RequireWithin(key, value, kStiffnessRatioRange);
      break;
    case ParameterKind::kBondTensile:
      RequireWithin(key, value, kBondStrengthRangeN);
      break;
    case ParameterKind::kShearModulus:
      RequireWithin(key, value, kShearModulusRangeMPa);
      break;
    case ParameterKind::kPoissonRatio:
      // The range contact.poisson_ratio accepts (E* needs nu < 0.5).
      RequireInHalfOpenRange(key, value, 0.0, 0.5);
      break;
    case ParameterKind::kNormalExponent:
      RequireWithin(key, value, kNormalExponentRange);
      break;
    case ParameterKind::kPorositySlope:
      // Per unit of void ratio a DEM porosity moves by less than 1; per % of relative density
      // by ~1e-3: 10 only guards against a unit mistake.
      RequireInRange(key, value, -10.0, 10.0);
      break;
    case ParameterKind::kPorosity:
      // The range `triaxcal run` accepts for sample.porosity.
      RequireInRange(key, value, 0.2, 0.9);
      break;
  }
}

}  // namespace

void ParameterSpec::Validate(const std::string& key) const {
  if (fixed) {
    CheckPhysical(*this, key, value);
    return;
  }
  CheckPhysical(*this, key + ".lower", lower);
  CheckPhysical(*this, key + ".upper", upper);
  if (!(lower < upper)) {
    throw ConfigError(key + ".lower = " + FormatValue(lower) + ": must be < " + key +
                      ".upper = " + FormatValue(upper));
  }
  RequireInRange(key + ".initial", value, lower, upper);
  if (log_scale && !(lower > 0.0)) {
    throw ConfigError(key + ".lower = " + FormatValue(lower) + ": must be > 0 with " + key +
                      ".log = true");
  }
  if (kind == ParameterKind::kBondTensile && !(lower > 0.0)) {
    // Strength 0 means "no bonds": switching bonds on and off is a model choice, not a value.
    throw ConfigError(key + ".lower = " + FormatValue(lower) +
                      ": must be > 0 when the bond strength is calibrated (0 = no bonds is a "
                      "fixed choice: \"" +
                      name + "\": 0)");
  }
}

ParameterSpace::ParameterSpace(std::vector<ParameterSpec> specs) : specs_(std::move(specs)) {
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    specs_[i].Validate("parameters." + specs_[i].name);
    for (std::size_t k = 0; k < i; ++k) {
      if (specs_[k].name == specs_[i].name) {
        throw ConfigError("parameters." + specs_[i].name + ": appears twice");
      }
    }
    if (!specs_[i].fixed) free_.push_back(i);
  }
}

std::size_t ParameterSpace::Find(const std::string& name) const {
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    if (specs_[i].name == name) return i;
  }
  return specs_.size();
}

double ParameterSpace::ToUnit(std::size_t j, double value) const {
  TRIAXCAL_CHECK(j < free_.size());
  const ParameterSpec& p = specs_[free_[j]];
  const double lo = Scale(p, p.lower), hi = Scale(p, p.upper);
  return std::clamp((Scale(p, value) - lo) / (hi - lo), 0.0, 1.0);
}

double ParameterSpace::FromUnit(std::size_t j, double u) const {
  TRIAXCAL_CHECK(j < free_.size());
  const ParameterSpec& p = specs_[free_[j]];
  if (!(u > 0.0)) return p.lower;  // also maps NaN to a bound rather than into the simulation
  if (u >= 1.0) return p.upper;
  const double lo = Scale(p, p.lower), hi = Scale(p, p.upper);
  return std::clamp(Unscale(p, lo + u * (hi - lo)), p.lower, p.upper);
}

std::vector<double> ParameterSpace::Values(const std::vector<double>& u) const {
  TRIAXCAL_CHECK(u.size() == free_.size());
  std::vector<double> values(specs_.size());
  for (std::size_t i = 0; i < specs_.size(); ++i) values[i] = specs_[i].value;
  for (std::size_t j = 0; j < free_.size(); ++j) values[free_[j]] = FromUnit(j, u[j]);
  return values;
}

std::vector<double> ParameterSpace::StartPoint() const {
  std::vector<double> u(free_.size());
  for (std::size_t j = 0; j < free_.size(); ++j) u[j] = ToUnit(j, specs_[free_[j]].value);
  return u;
}

}  // namespace triaxcal::calibrate
