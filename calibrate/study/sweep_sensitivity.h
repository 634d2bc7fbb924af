// Sensitivity measures of a sweep, per (parameter, response), from the responses at the design's
// points (calibrate/study/sweep_design.h):
//
//   one-at-a-time (OAT) designs: the least-squares slope b of the response R against the
//     parameter p over the base point and the points that moved only p (response units per
//     parameter unit), and its normalised form, the elasticity at the base point
//       oat_slope_normalised = b p0 / R0      (p0, R0: the base point's parameter and response),
//     i.e. the relative change of R per relative change of p. For a linear response it is exact.
//     0 when b = 0; undefined (empty) when p0 = 0 or R0 = 0 with b != 0.
//   Morris designs: for each step of a trajectory that moves factor i by direction d delta, the
//     elementary effect EE = d (R_after - R_before) / delta, delta in unit-hypercube coordinates
//     (each parameter scaled to [0, 1] over its range, in its scale), so EE has the response's
//     unit. Over the r effects of each factor (Morris 1991; Campolongo et al. 2007 for mu*):
//       morris_mu      = mean(EE)
//       morris_mu_star = mean(|EE|)
//       morris_sigma   = sample standard deviation of EE (divisor r - 1; empty for r < 2).
//     For R = c + sum_i b_i p_i on linear scales, EE_i = b_i (max_i - min_i) at every step: mu* is
//     |b_i| (max_i - min_i) and sigma 0.
// Points whose response is missing (failed runs, metrics that cannot be computed: NaN here) are
// left out; a slope needs two points, an elementary effect both of its ends.
// Grid and Latin-hypercube designs have no sensitivity summary here (their table is the result).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "calibrate/study/sweep_design.h"

namespace triaxcal::calibrate {

struct SensitivityRow {
  std::string parameter;  // the parameter's column name
  std::string response;   // the response's column name
  std::optional<double> oat_slope;
  std::optional<double> oat_slope_normalised;
  std::optional<double> morris_mu;
  std::optional<double> morris_mu_star;
  std::optional<double> morris_sigma;
  // OAT: points in the slope (base included); Morris: elementary effects averaged.
  int samples = 0;
};

// One row per parameter and response (parameters outer, in their order; responses inner).
// `responses[point][j]` is response j at design point `point` (NaN when missing). `notes`
// (may be null) receives one sentence per measure left undefined and why.
std::vector<SensitivityRow> ComputeSensitivity(const Design& design,
                                               const std::vector<DesignParameter>& parameters,
                                               const std::vector<std::string>& response_names,
                                               const std::vector<std::vector<double>>& responses,
                                               std::vector<std::string>* notes);

// sensitivity.csv: parameter, response, oat_slope_normalised, morris_mu_star, morris_sigma,
// oat_slope, morris_mu, samples (the first five are what scripts/plot/sweep.py reads); an empty
// cell where a measure is undefined or not part of the design.
std::string SensitivityCsv(const std::vector<SensitivityRow>& rows);

}  // namespace triaxcal::calibrate
