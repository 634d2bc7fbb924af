#include "calibrate/study/sweep_design.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "kernel/core/error.h"
#include "kernel/core/rng.h"

namespace triaxcal::calibrate {
namespace {

// A uniform integer in [0, n). floor(u n) with 53-bit u: the bias is below n / 2^53.
int UniformIndex(kernel::Rng* rng, int n) {
  return std::min(n - 1, static_cast<int>(std::floor(rng->Uniform() * n)));
}

// Fisher-Yates with UniformIndex, so the permutation is the same on every platform.
std::vector<int> Permutation(kernel::Rng* rng, int n) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[UniformIndex(rng, i + 1)]);
  return order;
}

void RequireRange(const DesignParameter& p, const char* design) {
  if (!(p.min < p.max)) {
    throw ConfigError("parameters." + p.name + ": min = " + FormatValue(p.min) + ", max = " +
                      FormatValue(p.max) + ": a " + design + " design needs min < max");
  }
  if (p.scale == ParameterScale::kLog && !(p.min > 0.0)) {
    throw ConfigError("parameters." + p.name + ".min = " + FormatValue(p.min) +
                      ": must be > 0 on a log scale");
  }
}

void RequireValues(const DesignParameter& p, const char* design) {
  if (p.values.empty()) {
    throw ConfigError("parameters." + p.name + ": a " + std::string(design) +
                      " design needs values (\"values\" or \"min\", \"max\" and \"levels\")");
  }
}

Design OneAtATime(const std::vector<DesignParameter>& parameters) {
  Design design;
  DesignPoint base;
  for (const DesignParameter& p : parameters) {
    RequireValues(p, "one-at-a-time");
    base.values.push_back(p.base);
  }
  base.unit.assign(parameters.size(), 0.0);
  design.points.push_back(base);
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    for (const double v : parameters[i].values) {
      if (v == parameters[i].base) continue;  // the base point is already there
      DesignPoint point = base;
      point.values[i] = v;
      point.changed = static_cast<int>(i);
      design.points.push_back(point);
    }
  }
  return design;
}

Design Grid(const std::vector<DesignParameter>& parameters) {
  Design design;
  std::size_t total = 1;
  for (const DesignParameter& p : parameters) {
    RequireValues(p, "grid");
    total *= p.values.size();
  }
  std::vector<std::size_t> index(parameters.size(), 0);
  for (std::size_t n = 0; n < total; ++n) {
    DesignPoint point;
    point.unit.assign(parameters.size(), 0.0);
    for (std::size_t i = 0; i < parameters.size(); ++i) {
      point.values.push_back(parameters[i].values[index[i]]);
    }
    design.points.push_back(point);
    // Odometer: the last parameter varies fastest.
    for (std::size_t i = parameters.size(); i-- > 0;) {
      if (++index[i] < parameters[i].values.size()) break;
      index[i] = 0;
    }
  }
  return design;
}

Design LatinHypercube(const DesignOptions& options,
                      const std::vector<DesignParameter>& parameters) {
  if (options.points < 2) {
    throw ConfigError("design.points = " + std::to_string(options.points) +
                      ": must be >= 2 for a Latin hypercube");
  }
  for (const DesignParameter& p : parameters) RequireRange(p, "Latin hypercube");
  const int n = options.points;
  kernel::Rng rng(options.seed);
  Design design;
  design.points.resize(n);
  for (DesignPoint& point : design.points) {
    point.values.resize(parameters.size());
    point.unit.resize(parameters.size());
  }
  // Dimension by dimension: a random assignment of strata to points, a random offset in each.
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const std::vector<int> strata = Permutation(&rng, n);
    for (int k = 0; k < n; ++k) {
      double u = (strata[k] + rng.Uniform()) / n;
      // Rounding may carry s + U up to s + 1; keep the point inside its stratum.
      while (u > 0.0 && std::floor(u * n) > strata[k]) u = std::nextafter(u, 0.0);
      design.points[k].unit[i] = u;
      design.points[k].values[i] = ValueAtUnit(parameters[i], u);
    }
  }
  return design;
}

Design Morris(const DesignOptions& options, const std::vector<DesignParameter>& parameters) {
  if (options.trajectories < 2) {
    throw ConfigError("design.trajectories = " + std::to_string(options.trajectories) +
                      ": must be >= 2 (sigma needs two elementary effects per parameter)");
  }
  if (options.levels < 2 || options.levels % 2 != 0) {
    throw ConfigError("design.levels = " + std::to_string(options.levels) +
                      ": must be an even number >= 2 (Morris levels)");
  }
  for (const DesignParameter& p : parameters) RequireRange(p, "Morris");
  const int p = options.levels;
  const int k = static_cast<int>(parameters.size());
  // delta = p / (2 (p - 1)) is p / 2 grid steps: a move keeps a point on the grid.
  const int delta_steps = p / 2;
  Design design;
  design.morris_delta = static_cast<double>(delta_steps) / (p - 1);
  auto unit_of = [p](int level) { return static_cast<double>(level) / (p - 1); };
  kernel::Rng rng(options.seed);
  for (int t = 0; t < options.trajectories; ++t) {
    // Per factor a direction, then a start level from which that move stays on [0, 1]:
    // levels 0 .. p - 1 - p/2 for +delta, p/2 .. p - 1 for -delta.
    std::vector<int> level(k), direction(k);
    for (int i = 0; i < k; ++i) {
      direction[i] = rng.Uniform() < 0.5 ? 1 : -1;
      const int start = UniformIndex(&rng, p - delta_steps);
      level[i] = direction[i] > 0 ? start : start + delta_steps;
    }
    const std::vector<int> order = Permutation(&rng, k);
    auto add_point = [&](int changed, int dir, int step) {
      DesignPoint point;
      point.trajectory = t;
      point.step = step;
      point.changed = changed;
      point.direction = dir;
      for (int i = 0; i < k; ++i) {
        point.unit.push_back(unit_of(level[i]));
        point.values.push_back(ValueAtUnit(parameters[i], point.unit.back()));
      }
      design.points.push_back(point);
    };
    add_point(-1, 0, 0);
    for (int s = 0; s < k; ++s) {
      const int i = order[s];
      level[i] += direction[i] * delta_steps;
      add_point(i, direction[i], s + 1);
    }
  }
  return design;
}

}  // namespace

const char* DesignKindName(DesignKind kind) {
  switch (kind) {
    case DesignKind::kOneAtATime:
      return "oat";
    case DesignKind::kGrid:
      return "grid";
    case DesignKind::kLatinHypercube:
      return "lhs";
    case DesignKind::kMorris:
      return "morris";
  }
  return "unknown";
}

double ValueAtUnit(const DesignParameter& parameter, double u) {
  // The ends exactly, so that a design's bounds are the job's bounds to the bit.
  if (u <= 0.0) return parameter.min;
  if (u >= 1.0) return parameter.max;
  // Clamped: rounding must not carry a value one ulp past a bound the job file set.
  const double v = parameter.scale == ParameterScale::kLog
                       ? parameter.min * std::pow(parameter.max / parameter.min, u)
                       : parameter.min + u * (parameter.max - parameter.min);
  return std::clamp(v, parameter.min, parameter.max);
}

std::vector<double> EvenlySpacedValues(const DesignParameter& parameter, int n) {
  std::vector<double> values;
  if (n <= 1) return {parameter.min};
  for (int j = 0; j < n; ++j) {
    values.push_back(ValueAtUnit(parameter, static_cast<double>(j) / (n - 1)));
  }
  return values;
}

Design MakeDesign(const DesignOptions& options, const std::vector<DesignParameter>& parameters) {
  TRIAXCAL_CHECK(!parameters.empty());
  Design design;
  switch (options.kind) {
    case DesignKind::kOneAtATime:
      design = OneAtATime(parameters);
      break;
    case DesignKind::kGrid:
      design = Grid(parameters);
      break;
    case DesignKind::kLatinHypercube:
      design = LatinHypercube(options, parameters);
      break;
    case DesignKind::kMorris:
      design = Morris(options, parameters);
      break;
  }
  design.kind = options.kind;
  return design;
}

}  // namespace triaxcal::calibrate
