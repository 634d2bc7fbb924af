// `triaxcal predict <calibration-dir> <lab test .json>... --out <dir> [--density NAME]
// [--threads N] [--quiet]`: runs a finished calibration's parameters on lab tests it did not
// fit and scores them against the lab, as the calibration scored the tests it fitted.
//
// The prediction is a calibration job with every parameter fixed at the calibration's best
// value (calibration.json) and the given lab tests as its conditions, evaluated once by the same
// code (calibrate/fit/calibration.h): the same simulation settings, packing seeds (curves averaged
// over them), density search and objective. Its DEM porosity per test: the calibrated density
// map at the test's lab density, or, for a calibration with named densities, the porosity of
// --density NAME (needed when it has several). Outputs: what `calibrate` writes (resolved.json
// holds the prediction job; fit/<test>/ the curves) plus prediction_table.csv, the fit table of
// the predicted tests (the columns of fit_table.csv). Figures: scripts/plot/calibration.py
// <dir> --kind fit. Exit codes: 0 every test ran, 1 a test failed, 2 bad input (nothing written),
// 130/143/129 stopped (run the same command again to resume).
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "calibrate/commands/commands.h"
#include "calibrate/fit/calibration_config.h"
#include "calibrate/io/input_file.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A JSON file of the calibration folder, read as every input is (calibrate/io/input_file.h: a
// regular file within the size limit, so a FIFO in its place cannot block the command).
json ReadJsonFile(const fs::path& path, const std::string& what) {
  const std::string text = ReadInputFile(path.string(), what);
  try {
    return ParseJobText(text);
  } catch (const ConfigError& e) {
    throw ConfigError("predict: " + path.string() + ": not valid JSON (" + what + "): " + e.what());
  }
}

// The calibrated value of parameter `name` (calibration.json "parameters").
double Calibrated(const json& summary, const std::string& name, const fs::path& file) {
  const json& parameters = summary.at("parameters");
  if (!parameters.contains(name) || !parameters[name].contains("value") ||
      !parameters[name]["value"].is_number()) {
    throw ConfigError("predict: " + file.string() + ": no calibrated value of '" + name + "'");
  }
  return parameters[name]["value"].get<double>();
}

// The calibration's resolved job turned into the prediction's: every parameter fixed at its
// calibrated value, the lab tests as conditions, no twin reference, no identifiability. Lab
// paths are written relative to the prediction's own folder `out` (which the job is then read
// against), so that its resolved.json names no machine path and stays valid when the folder
// moves with the lab files, as a calibration's conditions.csv does.
json PredictionJob(const fs::path& calibration_dir, const std::vector<std::string>& lab_files,
                   const std::string& density, const fs::path& out) {
  const fs::path resolved_path = calibration_dir / "resolved.json";
  const fs::path summary_path = calibration_dir / "calibration.json";
  json job = ReadJsonFile(resolved_path, "calibration's resolved job");
  const json summary = ReadJsonFile(summary_path, "calibration's result");
  if (!summary.value("complete", false)) {
    throw ConfigError("predict: " + summary_path.string() +
                      ": the calibration did not finish (\"complete\": false): resume it first");
  }
  for (auto& [name, value] : job["parameters"].items()) {
    if (name == "bond_shear_over_tensile") continue;
    value = json{{"fixed", Calibrated(summary, name, summary_path)}};
  }
  const bool map = job.contains("density_map");
  if (map) {
    for (const char* name : {"porosity_at_reference", "porosity_slope"}) {
      job["density_map"][name] = json{{"fixed", Calibrated(summary, name, summary_path)}};
    }
    if (!density.empty()) {
      throw ConfigError("predict --density " + density +
                        ": the calibration has a density map, which gives each test's porosity "
                        "from its lab density: leave --density out");
    }
  } else {
    bool known = density.empty();
    for (json& d : job["densities"]) {
      const std::string name = d.at("name");
      d["porosity"] = json{{"fixed", Calibrated(summary, "porosity_" + name, summary_path)}};
      known |= name == density;
    }
    if (!known) {
      throw ConfigError("predict --density " + density +
                        ": not a density of the calibration (resolved.json \"densities\")");
    }
    if (density.empty() && job["densities"].size() > 1) {
      throw ConfigError("predict: the calibration has " + std::to_string(job["densities"].size()) +
                        " densities and no density map: say which porosity the tests take with "
                        "--density NAME");
    }
  }
  json conditions = json::array();
  for (const std::string& file : lab_files) {
    const fs::path relative = fs::absolute(file).lexically_normal().lexically_relative(
        fs::absolute(out).lexically_normal());
    json condition = {{"lab_metadata", relative.string()}};
    if (!density.empty()) condition["density"] = density;
    conditions.push_back(condition);
  }
  job["conditions"] = conditions;
  job.erase("synthetic_reference");
  job["identifiability"] = {{"enabled", false}};
  return job;
}

struct PredictArguments {
  std::string calibration_dir, out, density;
  std::vector<std::string> lab_files;
  int threads = 0;  // 0: all cores
  bool quiet = false;
};

int Predict(const PredictArguments& arguments) {
  const std::string& calibration_dir = arguments.calibration_dir;
  const std::string& out = arguments.out;
  const std::vector<std::string>& lab_files = arguments.lab_files;
  if (fs::weakly_canonical(out) == fs::weakly_canonical(calibration_dir)) {
    throw ConfigError("predict --out " + out + ": is the calibration's own folder");
  }

  // Everything refused before anything is written: the calibration's files, and each lab test
  // (loaded and checked by the job parser, which names the file).
  const json document = PredictionJob(calibration_dir, lab_files, arguments.density, out);
  CalibrationJob job;
  try {
    job = ParseCalibrationJob(document, out, /*evaluate_only=*/true);
  } catch (const ConfigError& error) {
    throw ConfigError(std::string("predict: ") + error.what());
  }
  const int code = CalibrateInto(
      "predict", job, calibration_dir + " on " + std::to_string(lab_files.size()) + " lab tests",
      out, arguments.threads, arguments.quiet);
  const fs::path table = fs::path(out) / "fit_table.csv";
  if (fs::exists(table)) {
    std::ifstream in(table);
    std::stringstream text;
    text << in.rdbuf();
    WriteFilesAtomically({{(fs::path(out) / "prediction_table.csv").string(), text.str()}});
  }
  return code;
}

}  // namespace

CommandAction DeclarePredictCommand(CLI::App* app) {
  auto arguments = std::make_shared<PredictArguments>();
  DescribeCommand(app, "run a finished calibration's parameters on other lab tests, scored",
                  "triaxcal predict out/kfs_fit data/lab/kfs/TMD2.json data/lab/kfs/TMD4.json "
                  "--out out/kfs_predict");
  app->add_option("calibration-dir", arguments->calibration_dir,
                  "the --out folder of a finished `triaxcal calibrate`")
      ->required()
      ->type_name("DIR");
  app->add_option("lab-files", arguments->lab_files, "lab test metadata files (data/lab/...)")
      ->required()
      ->type_name("FILE");
  AddOutOption(app, &arguments->out,
               "output folder: prediction_table.csv, fit/<test>/, ... (new, empty,\n"
               "or this prediction's: it resumes)");
  app->add_option("--density", arguments->density,
                  "the calibrated density whose porosity the tests take (needed when\n"
                  "the calibration has several densities and no density map)")
      ->type_name("NAME");
  AddThreadsOption(app, &arguments->threads, "cores to use, 1 to 1024 (default: all)");
  AddQuietFlag(app, &arguments->quiet, "no progress lines");
  return [arguments] { return Predict(*arguments); };
}

}  // namespace triaxcal::calibrate
