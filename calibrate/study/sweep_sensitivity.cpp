#include "calibrate/study/sweep_sensitivity.h"

#include <cmath>
#include <cstdio>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

std::string Cell(const std::optional<double>& value) {
  if (!value) return "";
  char text[40];
  std::snprintf(text, sizeof text, "%.10g", *value);
  return text;
}

// OAT measures of parameter i and response j.
void OneAtATime(const Design& design, const std::vector<DesignParameter>& parameters, std::size_t i,
                const std::string& response, std::size_t j,
                const std::vector<std::vector<double>>& responses, SensitivityRow* row,
                std::vector<std::string>* notes) {
  // The base point is the design's first (sweep_design.h); its p is the base value.
  const double p0 = parameters[i].base;
  const double r0 = responses[0][j];
  std::vector<double> x, y;
  for (std::size_t n = 0; n < design.points.size(); ++n) {
    const DesignPoint& point = design.points[n];
    if (n != 0 && point.changed != static_cast<int>(i)) continue;
    if (!std::isfinite(responses[n][j])) continue;
    x.push_back(point.values[i]);
    y.push_back(responses[n][j]);
  }
  row->samples = static_cast<int>(x.size());
  if (x.size() < 2) {
    if (notes) {
      notes->push_back("oat_slope of " + response + " for " + parameters[i].name + ": " +
                       std::to_string(x.size()) + " point(s) with a value, 2 needed");
    }
    return;
  }
  double x_mean = 0.0, y_mean = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    x_mean += x[k];
    y_mean += y[k];
  }
  x_mean /= x.size();
  y_mean /= y.size();
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sxx += (x[k] - x_mean) * (x[k] - x_mean);
    sxy += (x[k] - x_mean) * (y[k] - y_mean);
  }
  TRIAXCAL_CHECK(sxx > 0.0);  // the design's values of a parameter are distinct
  const double slope = sxy / sxx;
  row->oat_slope = slope;
  if (slope == 0.0) {
    row->oat_slope_normalised = 0.0;
  } else if (std::isfinite(r0) && r0 != 0.0 && p0 != 0.0) {
    row->oat_slope_normalised = slope * p0 / r0;
  } else if (notes) {
    notes->push_back("oat_slope_normalised of " + response + " for " + parameters[i].name +
                     ": undefined (" +
                     (p0 == 0.0           ? std::string("base ") + parameters[i].name + " = 0"
                      : std::isfinite(r0) ? "base " + response + " = 0"
                                          : "no base " + response) +
                     "); oat_slope is given");
  }
}

// Morris measures of factor i and response j.
void Morris(const Design& design, const std::vector<DesignParameter>& parameters, std::size_t i,
            const std::string& response, std::size_t j,
            const std::vector<std::vector<double>>& responses, SensitivityRow* row,
            std::vector<std::string>* notes) {
  std::vector<double> effects;
  for (std::size_t n = 1; n < design.points.size(); ++n) {
    const DesignPoint& point = design.points[n];
    if (point.changed != static_cast<int>(i) || point.step < 1) continue;
    // The step's other end is the previous point of the same trajectory.
    TRIAXCAL_CHECK(design.points[n - 1].trajectory == point.trajectory);
    const double before = responses[n - 1][j], after = responses[n][j];
    if (!std::isfinite(before) || !std::isfinite(after)) continue;
    effects.push_back(point.direction * (after - before) / design.morris_delta);
  }
  row->samples = static_cast<int>(effects.size());
  if (effects.empty()) {
    if (notes) {
      notes->push_back("Morris measures of " + response + " for " + parameters[i].name +
                       ": no elementary effect with both ends computed");
    }
    return;
  }
  double sum = 0.0, sum_abs = 0.0;
  for (const double e : effects) {
    sum += e;
    sum_abs += std::fabs(e);
  }
  const double mean = sum / effects.size();
  row->morris_mu = mean;
  row->morris_mu_star = sum_abs / effects.size();
  if (effects.size() >= 2) {
    double ss = 0.0;
    for (const double e : effects) ss += (e - mean) * (e - mean);
    row->morris_sigma = std::sqrt(ss / (effects.size() - 1));
  } else if (notes) {
    notes->push_back("morris_sigma of " + response + " for " + parameters[i].name +
                     ": 1 elementary effect, 2 needed");
  }
}

}  // namespace

std::vector<SensitivityRow> ComputeSensitivity(const Design& design,
                                               const std::vector<DesignParameter>& parameters,
                                               const std::vector<std::string>& response_names,
                                               const std::vector<std::vector<double>>& responses,
                                               std::vector<std::string>* notes) {
  TRIAXCAL_CHECK(responses.size() == design.points.size());
  std::vector<SensitivityRow> rows;
  if (design.kind != DesignKind::kOneAtATime && design.kind != DesignKind::kMorris) return rows;
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    for (std::size_t j = 0; j < response_names.size(); ++j) {
      SensitivityRow row;
      row.parameter = parameters[i].name;
      row.response = response_names[j];
      if (design.kind == DesignKind::kOneAtATime) {
        OneAtATime(design, parameters, i, response_names[j], j, responses, &row, notes);
      } else {
        Morris(design, parameters, i, response_names[j], j, responses, &row, notes);
      }
      rows.push_back(row);
    }
  }
  return rows;
}

std::string SensitivityCsv(const std::vector<SensitivityRow>& rows) {
  std::string out =
      "parameter,response,oat_slope_normalised,morris_mu_star,morris_sigma,oat_slope,morris_mu,"
      "samples\n";
  for (const SensitivityRow& r : rows) {
    out += r.parameter + "," + r.response + "," + Cell(r.oat_slope_normalised) + "," +
           Cell(r.morris_mu_star) + "," + Cell(r.morris_sigma) + "," + Cell(r.oat_slope) + "," +
           Cell(r.morris_mu) + "," + std::to_string(r.samples) + "\n";
  }
  return out;
}

}  // namespace triaxcal::calibrate
