// Small calibration jobs the job-parsing tests start from and modify: one place, so that every
// test of the job format agrees on what a valid job is.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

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

// Two real Fundao tests fitted (TX-18: e 0.809, drained 100 kPa; TX-02: e 0.838, undrained
// 200 kPa) on a 12 x 24 mm sample (~250 spheres) to 3 %, friction and the map's porosity at
// e = 0.8 free, its slope fixed at 0.5; four BOBYQA evaluations, ~4 s. Absolute lab paths (the
// job file may be written anywhere).
inline nlohmann::json TinyMapJob() {
  const std::string lab = std::string(TRIAXCAL_SOURCE_DIR) + "/data/lab/fundao/";
  return nlohmann::json::parse(R"({
    "simulation": {"sample": {"diameter_mm": 12, "height_mm": 24, "generation_friction": "auto",
                              "porosity_tolerance": 0.005},
                   "test": {"axial_strain_end_pct": 3, "measurement_radius_mm": 5}},
    "density_map": {"variable": "void_ratio", "reference": 0.8,
                    "porosity_at_reference": {"initial": 0.42, "lower": 0.38, "upper": 0.45},
                    "porosity_slope": 0.5},
    "conditions": [{"lab_metadata": ")" +
                               lab + R"(TX-18.json"},
                   {"lab_metadata": ")" +
                               lab + R"(TX-02.json"}],
    "parameters": {"friction": {"initial": 0.3, "lower": 0.1, "upper": 1.0}},
    "optimizer": {"local_algorithm": "bobyqa", "max_evaluations": 4},
    "identifiability": {"enabled": false}
  })");
}

}  // namespace triaxcal::calibrate::testing
