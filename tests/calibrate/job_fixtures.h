// Small calibration jobs the job-parsing tests start from and modify: one place, so that every
// test of the job format agrees on what a valid job is.
#pragma once

#include <nlohmann/json.hpp>

namespace triaxcal::calibrate::testing {

// A small valid twin: two synthetic conditions, friction and kn free, reference seed 7, the
// sample seed left at its default (1).
inline nlohmann::json TwinJob() {
  return nlohmann::json::parse(R"({
    "simulation": {"sample": {"diameter_mm": 12, "height_mm": 24, "generation_friction": 0.3},
                   "test": {"axial_strain_end_pct": 4, "measurement_radius_mm": 5}},
    "densities": [{"name": "loose", "porosity": 0.42}],
    "conditions": [{"confining_kPa": 100, "drainage": "drained"},
                   {"confining_kPa": 200, "drainage": "undrained", "name": "u200"}],
    "synthetic_reference": {"seed": 7, "parameters": {"friction": 0.5}},
    "parameters": {"friction": {"initial": 0.3, "lower": 0.1, "upper": 1.0},
                   "kn_N_per_m": {"initial": 3e4, "lower": 1e4, "upper": 1e6, "log": true}}
  })");
}

// A lab job on two real Fundao tests (paths relative to the source folder); no synthetic
// reference, so no reference seeds.
inline nlohmann::json LabJob() {
  return nlohmann::json::parse(R"({
    "simulation": {"sample": {"diameter_mm": 12, "height_mm": 24, "generation_friction": 0.3},
                   "test": {"axial_strain_end_pct": 10, "measurement_radius_mm": 5}},
    "conditions": [{"lab_metadata": "data/lab/fundao/TX-18.json"},
                   {"lab_metadata": "data/lab/fundao/TX-02.json", "axial_strain_end_pct": 5}],
    "parameters": {"friction": {"initial": 0.3, "lower": 0.1, "upper": 1.0}}
  })");
}

}  // namespace triaxcal::calibrate::testing
