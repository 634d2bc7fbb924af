// The micro-parameters a calibration varies, their bounds and scaling, and the map between their
// physical values and the optimiser's coordinates.
//
// The optimiser works in the unit box: each free parameter p with bounds [lo, hi] becomes
//   u = (s(p) - s(lo)) / (s(hi) - s(lo)),   s(p) = ln p (log scaling) or p (linear),
// so every coordinate spans [0, 1] whatever its unit (friction 0.1-1, kn 1e4-1e6 N/m) and
// OptimizerOptions' steps and tolerances mean the same fraction of every box. Log scaling suits
// a parameter whose plausible values span decades (stiffness, bond strength); it requires lo > 0.
//
// Fixed parameters keep their value and are not optimiser coordinates. Physical values are SI
// except where the job file's name says otherwise: the names are the job file's keys
// ("kn_N_per_m", "bond_tensile_N", "porosity_<density>") and the history.csv columns.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace triaxcal::calibrate {

// What a parameter sets in the simulation.
enum class ParameterKind {
  kFriction,         // "friction": particle-particle Coulomb friction mu (-)
  kNormalStiffness,  // "kn_N_per_m": particle normal stiffness kn, N/m
  kStiffnessRatio,   // "kn_over_ks": kn / ks (-)
  kBondTensile,      // "bond_tensile_N": contact-bond tensile strength, N (shear = ratio x it)
  kRollingFriction,  // "rolling_friction": rolling resistance mu_r (-), either law
  kShearModulus,     // "shear_modulus_MPa": Hertz-Mindlin grain shear modulus G, MPa
  kPoissonRatio,     // "poisson_ratio": Hertz-Mindlin grain Poisson's ratio nu (-)
  kNormalExponent,   // "normal_exponent": the Hertz law's exponent alpha, Fn ~ delta^alpha (-)
  kPorosity,         // "porosity_<density>": DEM target porosity of one density (-); also a
                     // density map's "porosity_at_reference"
  kPorositySlope,    // "porosity_slope": a density map's DEM porosity per unit of its variable
};

struct ParameterSpec {
  // Job-file name and history.csv column, e.g. "friction", "porosity_loose".
  std::string name;
  ParameterKind kind = ParameterKind::kFriction;
  // The density a kPorosity parameter belongs to (empty otherwise).
  std::string density;
  // Fixed: `value` is used as is. Free: `value` is the optimiser's start.
  bool fixed = true;
  double value = 0.0;
  // Bounds of a free parameter (physical units); lower < upper, lower <= value <= upper.
  double lower = 0.0;
  double upper = 0.0;
  // Optimise ln(value) instead of value; needs lower > 0.
  bool log_scale = false;

  // Throws ConfigError naming `key` (the job-file key path of this parameter), the value and the
  // rule, e.g. "parameters.friction.lower = 0.8: must be < parameters.friction.upper = 0.6".
  void Validate(const std::string& key) const;
};

class ParameterSpace {
 public:
  ParameterSpace() = default;
  // Validates each spec (key "parameters.<name>") and rejects repeated names.
  explicit ParameterSpace(std::vector<ParameterSpec> specs);

  // Every parameter, fixed and free, in the order given.
  const std::vector<ParameterSpec>& parameters() const { return specs_; }
  // Indices into parameters() of the free ones: optimiser coordinate j is parameter free()[j].
  const std::vector<std::size_t>& free() const { return free_; }
  std::size_t dimension() const { return free_.size(); }
  // Index of the parameter named `name`, or parameters().size() if none.
  std::size_t Find(const std::string& name) const;

  // Unit coordinate of free parameter j at physical `value` (clamped to [0, 1]).
  double ToUnit(std::size_t j, double value) const;
  // Physical value of free parameter j at unit coordinate u (clamped to [0, 1]); u = 0 and
  // u = 1 give the bounds exactly.
  double FromUnit(std::size_t j, double u) const;

  // All physical values (parameters() order) at unit point u (size dimension()).
  std::vector<double> Values(const std::vector<double>& u) const;
  // The unit point of the start values.
  std::vector<double> StartPoint() const;

 private:
  std::vector<ParameterSpec> specs_;
  std::vector<std::size_t> free_;
};

}  // namespace triaxcal::calibrate
