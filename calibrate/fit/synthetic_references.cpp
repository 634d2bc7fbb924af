#include "calibrate/fit/synthetic_references.h"

#include <cstddef>
#include <cstdio>
#include <stdexcept>

#include "calibrate/distributed/ranks.h"
#include "calibrate/fit/calibration_format.h"
#include "calibrate/fit/packing_average.h"
#include "calibrate/io/output_files.h"
#include "calibrate/output/run_outputs.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using format::CreateFolder;
using format::Short;
using nlohmann::ordered_json;

Drainage LabDrainage(kernel::Drainage drainage) {
  return drainage == kernel::Drainage::kDrained ? Drainage::kDrained : Drainage::kUndrained;
}

std::string Cell12(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

// --- Synthetic references, as lab-format files ------------------------------------------------

// The lab-format metadata of a synthetic reference: every key the loader requires, each saying
// loudly that this is not laboratory data.
ordered_json SyntheticMetadata(const CalibrationJob& job, std::size_t c,
                               const kernel::TriaxialResult& result) {
  const ConditionSpec& condition = job.conditions[c];
  const std::vector<double>& v = job.synthetic.values;
  const std::string parameters =
      "friction " + Short(v[0]) + ", kn " + Short(v[1]) + " N/m, kn/ks " + Short(v[2]) +
      ", bond tensile " + Short(v[3]) + " N (shear " +
      Short(v[3] * job.synthetic.bond_shear_over_tensile) + " N), porosity " +
      Short(ConditionPorosity(job, c, v)) + ", packing " + SeedsDescription(job.synthetic);
  const double p0 = result.curve.empty() ? condition.confining_stress / 1000.0
                                         : result.curve.front().mean_effective / 1000.0;
  return ordered_json{
      {"format", kLabTestFormat},
      {"test_id", "SYNTHETIC-" + condition.name},
      {"data_set", "synthetic"},
      {"material",
       "SYNTHETIC reference curve simulated by triaxcal (twin experiment), not a "
       "material and not laboratory data: " +
           parameters},
      {"test_type", "triaxial_compression"},
      {"drainage", DrainageName(LabDrainage(condition.drainage))},
      {"curve_file", "reference.csv"},
      {"columns",
       {{"axial_strain_pct", "simulated axial strain (synthetic)"},
        {"deviator_kPa", "simulated deviator (synthetic)"},
        {"volumetric_strain_pct", "simulated volumetric strain (synthetic)"},
        {"excess_pore_pressure_kPa", "simulated excess pore pressure (synthetic; 0 drained)"},
        {"mean_effective_kPa", "simulated mean effective stress (synthetic)"}}},
      {"confining_kPa", condition.confining_stress / 1000.0},
      {"mean_effective_initial_kPa", p0 > 0.0 ? p0 : condition.confining_stress / 1000.0},
      {"void_ratio_initial", nullptr},
      {"dry_density_g_cm3", nullptr},
      {"relative_density_pct", nullptr},
      {"density_note", "synthetic: DEM porosity " + Short(ConditionPorosity(job, c, v)) +
                           " (consolidated " + Short(result.porosity_consolidated) + ")"},
      {"specific_gravity", nullptr},
      {"specific_gravity_note", "synthetic: particle density " +
                                    Short(job.simulation.base.sample.particle_density) +
                                    " kg/m3 in the simulation"},
      {"specimen_preparation", nullptr},
      {"source", "triaxcal calibrate, synthetic_reference of the job in ../../resolved.json"},
      {"source_file", "reference/" + condition.name + "/curve.csv"},
      {"source_sha256", "not applicable: synthetic"},
      {"licence", "synthetic data made by triaxcal; no restriction"},
      {"attribution", "SYNTHETIC (triaxcal twin experiment)"},
      {"notes",
       {"SYNTHETIC: made by triaxcal at the synthetic reference's parameters with "
        "packing " +
        SeedsDescription(job.synthetic) +
        ", different from the calibration's; never mix with laboratory data."}},
      {"conversion", {"curve.csv of the reference run, columns renamed to the lab format"}}};
}

std::string SyntheticCurveCsv(const std::vector<kernel::CurvePoint>& curve) {
  std::string out =
      "axial_strain_pct,deviator_kPa,volumetric_strain_pct,excess_pore_pressure_kPa,"
      "mean_effective_kPa\n";
  for (const kernel::CurvePoint& c : curve) {
    out += Cell12(c.axial_strain * 100.0) + "," + Cell12(c.deviator / 1000.0) + "," +
           Cell12(c.volumetric_strain * 100.0) + "," + Cell12(c.excess_pore_pressure / 1000.0) +
           "," + Cell12(c.mean_effective / 1000.0) + "\n";
  }
  return out;
}

}  // namespace

std::vector<LabTest> SyntheticReferences(const CalibrationJob& job,
                                         const ConditionSimulator& simulate, const fs::path& out,
                                         const std::function<void(const std::string&)>& log,
                                         std::vector<std::string>* metadata_paths) {
  const fs::path root = out / "reference";
  bool missing = false;
  for (const ConditionSpec& c : job.conditions) {
    missing |= !fs::exists(root / c.name / "reference.json");
  }
  if (missing) {
    if (log)
      log("simulating the synthetic reference curves (packing " + SeedsDescription(job.synthetic) +
          ")");
    const std::vector<SimulatedCondition> runs =
        SimulateOverPackings(simulate, job, job.synthetic.values,
                             job.synthetic.bond_shear_over_tensile, job.synthetic.seeds, nullptr);
    for (std::size_t c = 0; c < runs.size(); ++c) {
      const kernel::TriaxialResult& r = runs[c].result;
      // Runs stop only when asked to (Ctrl-C): nothing is written, the next start redoes it.
      if (r.status == kernel::TriaxialStatus::kStopped) throw CalibrationInterrupted();
      if (r.status != kernel::TriaxialStatus::kCompleted) {
        throw std::runtime_error("synthetic reference of condition '" + job.conditions[c].name +
                                 "' failed (" + kernel::TriaxialStatusName(r.status) +
                                 "): " + r.message);
      }
    }
    for (std::size_t c = 0; c < runs.size(); ++c) {
      const ConditionSpec& condition = job.conditions[c];
      const fs::path folder = root / condition.name;
      if (fs::exists(folder / "reference.json")) continue;
      CreateFolder(folder);
      ordered_json summary =
          SummaryJson(runs[c].result, condition.drainage, condition.confining_stress);
      summary["synthetic"] = true;
      summary["note"] =
          "SYNTHETIC reference run of a twin experiment (triaxcal calibrate), not "
          "laboratory data";
      // reference.json last: its presence marks the folder complete.
      WriteFilesAtomically(
          {{(folder / "curve.csv").string(), CurveCsv(runs[c].result.curve)},
           {(folder / "summary.json").string(), summary.dump(2) + "\n"},
           {(folder / "reference.csv").string(), SyntheticCurveCsv(runs[c].result.curve)}});
      WriteFilesAtomically({{(folder / "reference.json").string(),
                             SyntheticMetadata(job, c, runs[c].result).dump(2) + "\n"}});
    }
  }
  // In an MPI job rank 0 wrote them: every rank reads them once it has.
  distributed::Barrier();
  std::vector<LabTest> tests;
  for (const ConditionSpec& c : job.conditions) {
    const std::string path = (root / c.name / "reference.json").string();
    tests.push_back(LoadLabTest(path));  // read back: a resumed job sees the same numbers
    metadata_paths->push_back(path);
  }
  return tests;
}

}  // namespace triaxcal::calibrate
