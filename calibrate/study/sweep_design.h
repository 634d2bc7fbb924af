// Designs of a parameter sweep: which parameter values each point of a sweep takes. Four kinds:
//
//   one-at-a-time (OAT): the base point, then each parameter alone moved to each of its values
//     while the others stay at the base. 1 + sum_i (values of i other than its base) points.
//   grid: the full factorial of every parameter's values, the first parameter varying slowest.
//     prod_i (values of i) points.
//   Latin hypercube (LHS): n points; in every dimension the range is cut into n equal strata (in
//     the parameter's scale) and each stratum holds exactly one point, at a uniformly random
//     position inside it (McKay, Beckman & Conover 1979). Seeded.
//   Morris elementary effects (Morris 1991): r trajectories of k + 1 points on a p-level grid of
//     the unit hypercube, levels j / (p - 1); each trajectory starts at a random grid point and
//     moves each factor once, in a random order, by +/- delta with delta = p / (2 (p - 1)) (p
//     even, so every point stays on the grid). r (k + 1) points. Seeded.
//
// Values live in the job's units (the sweep file's). A parameter on a log scale maps the unit
// interval as v = min (max / min)^u instead of v = min + u (max - min); LHS strata and Morris
// levels are then equal in log space. Random numbers come from kernel::Rng (bit-for-bit the same
// on every platform), so a seed gives the same design everywhere.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace triaxcal::calibrate {

enum class DesignKind { kOneAtATime, kGrid, kLatinHypercube, kMorris };

// "oat", "grid", "lhs", "morris".
const char* DesignKindName(DesignKind kind);

enum class ParameterScale { kLinear, kLog };

// One swept parameter, as the design sees it (already validated by the sweep job's parser).
struct DesignParameter {
  std::string name;  // the table column, e.g. "friction", "kn_N_per_m", "confining_kPa"
  ParameterScale scale = ParameterScale::kLinear;
  // Range for LHS and Morris, job units; min < max (min > 0 on a log scale).
  double min = 0.0;
  double max = 0.0;
  // Values for OAT and grid, job units, distinct.
  std::vector<double> values;
  // The base point's value (OAT).
  double base = 0.0;
};

struct DesignOptions {
  DesignKind kind = DesignKind::kOneAtATime;
  // LHS: number of points (>= 2).
  int points = 10;
  // Morris: trajectories r (>= 2, so that sigma exists) and grid levels p (even, >= 2).
  int trajectories = 10;
  int levels = 4;
  // LHS and Morris.
  std::uint64_t seed = 1;
};

// One point of a design.
struct DesignPoint {
  // One value per parameter, job units, in the parameters' order.
  std::vector<double> values;
  // Unit-hypercube coordinates (LHS, Morris; 0 for OAT and grid).
  std::vector<double> unit;
  // OAT: the parameter moved away from the base (-1 for the base point). Morris: the factor
  // this point moved relative to the previous point of its trajectory (-1 for a trajectory's
  // first point). -1 for grid and LHS.
  int changed = -1;
  // Morris: +1 or -1, the direction of that move. 0 otherwise.
  int direction = 0;
  // Morris: the trajectory (0-based) and the point's position in it. -1 otherwise.
  int trajectory = -1;
  int step = -1;
};

struct Design {
  DesignKind kind = DesignKind::kOneAtATime;
  std::vector<DesignPoint> points;
  // Morris: delta = p / (2 (p - 1)), in unit-hypercube coordinates. 0 otherwise.
  double morris_delta = 0.0;
};

// The points of a design. Throws ConfigError (naming design.* keys) for options a design cannot
// use: LHS with points < 2, Morris with trajectories < 2 or odd / too few levels, OAT or grid
// with a parameter without values, LHS or Morris with min >= max or a log range with min <= 0.
Design MakeDesign(const DesignOptions& options, const std::vector<DesignParameter>& parameters);

// The value of a parameter at unit coordinate u in [0, 1] (its scale applied).
double ValueAtUnit(const DesignParameter& parameter, double u);

// n evenly spaced values from min to max inclusive in the parameter's scale (n >= 2); for n = 1,
// just min. Used for grid and OAT parameters given as a range and a level count.
std::vector<double> EvenlySpacedValues(const DesignParameter& parameter, int n);

}  // namespace triaxcal::calibrate
