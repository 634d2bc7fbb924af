// `triaxcal import-lab <file.csv> --out <dir> --test-id ID --drainage drained|undrained
// --confining-kPa P --map axial_strain_pct=<column> --map deviator_kPa=<column> ...`: a user's
// own triaxial test in, as <dir>/<ID>.json + <dir>/<ID>.csv in the triaxcal-lab-test/1 format
// (data/lab/README.md), which a calibration job names as {"lab_metadata": "<dir>/<ID>.json"}.
//
// The conversion is calibrate/lab/lab_import.h; the writing calibrate/lab/lab_writer.h. Order, so
// that bad input writes nothing: parse the options, read and convert the whole file, check the
// texts by the loader's rules, and only then create <dir> and write the two files atomically.
// Exit codes: 0 written; 2 bad input (ConfigError, from main), nothing written.
#include <cstdio>
#include <string>
#include <vector>

#include "calibrate/commands/arguments.h"
#include "calibrate/commands/commands.h"
#include "calibrate/io/input_file.h"
#include "calibrate/lab/lab_import.h"
#include "calibrate/lab/lab_writer.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

constexpr const char* kUsage =
    "triaxcal import-lab <file.csv> --out <dir> --test-id ID --drainage drained|undrained "
    "--confining-kPa P --map axial_strain_pct=<column> --map deviator_kPa=<column> ... "
    "(triaxcal import-lab --help)";

// `value` as one of `names` (each the option's text for the value at the same index).
template <typename T>
T Choice(const std::string& option, const std::string& value,
         const std::vector<std::pair<const char*, T>>& names) {
  std::string allowed;
  for (const auto& [name, choice] : names) {
    if (value == name) return choice;
    allowed += (allowed.empty() ? "" : ", ") + std::string(name);
  }
  throw ConfigError("import-lab " + option + " " + CutForMessage(value) + ": must be one of " +
                    allowed);
}

// "--map column=source_column": the format column must be one the format knows.
void AddMapping(const std::string& text, LabImportSpec* spec) {
  const std::size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0 || equals + 1 == text.size()) {
    throw ConfigError("import-lab --map " + CutForMessage(text) +
                      ": must be <format column>=<column of the file>, e.g. "
                      "deviator_kPa=\"q (kPa)\"");
  }
  const std::string column = text.substr(0, equals);
  const std::string source_column = text.substr(equals + 1);
  std::string known;
  bool found = false;
  for (const LabCurveColumn& c : LabCurveColumns()) {
    found |= column == c.name;
    known += (known.empty() ? "" : ", ") + std::string(c.name);
  }
  if (!found) {
    throw ConfigError("import-lab --map " + CutForMessage(text) + ": unknown format column '" +
                      CutForMessage(column) + "' (known: " + known + ")");
  }
  if (!spec->column_of.emplace(column, source_column).second) {
    throw ConfigError("import-lab --map " + CutForMessage(text) + ": " + column +
                      " is already mapped to '" + CutForMessage(spec->column_of[column]) + "'");
  }
}

}  // namespace

int RunImportLabCommand(const std::vector<std::string>& args) {
  LabImportSpec spec;
  std::string out;
  bool replace = false;
  ArgumentReader reader("import-lab", args);
  while (reader.More()) {
    std::string positional;
    if (reader.Option("--out")) {
      out = reader.Text();
    } else if (reader.Option("--test-id")) {
      spec.test_id = reader.Text();
    } else if (reader.Option("--drainage")) {
      spec.drainage =
          Choice<Drainage>("--drainage", reader.Text(),
                           {{"drained", Drainage::kDrained}, {"undrained", Drainage::kUndrained}});
    } else if (reader.Option("--confining-kPa")) {
      spec.confining_kPa = reader.Number();
    } else if (reader.Option("--mean-effective-initial-kPa")) {
      spec.mean_effective_initial_kPa = reader.Number();
    } else if (reader.Option("--void-ratio")) {
      spec.void_ratio = reader.Number();
    } else if (reader.Option("--relative-density-pct")) {
      spec.relative_density_pct = reader.Number();
    } else if (reader.Option("--dry-density-g-cm3")) {
      spec.dry_density_g_cm3 = reader.Number();
    } else if (reader.Option("--specific-gravity")) {
      spec.specific_gravity = reader.Number();
    } else if (reader.Option("--map")) {
      AddMapping(reader.Text(), &spec);
    } else if (reader.Option("--strain-unit")) {
      spec.strain_unit =
          Choice<StrainUnit>("--strain-unit", reader.Text(),
                             {{"pct", StrainUnit::kPercent}, {"fraction", StrainUnit::kFraction}});
    } else if (reader.Option("--stress-unit")) {
      spec.stress_unit = Choice<StressUnit>("--stress-unit", reader.Text(),
                                            {{"kPa", StressUnit::kKilopascal},
                                             {"MPa", StressUnit::kMegapascal},
                                             {"Pa", StressUnit::kPascal}});
    } else if (reader.Option("--volumetric-strain-positive")) {
      spec.dilation_positive = Choice<bool>("--volumetric-strain-positive", reader.Text(),
                                            {{"compression", false}, {"dilation", true}});
    } else if (reader.Option("--delimiter")) {
      spec.delimiter =
          Choice<char>("--delimiter", reader.Text(),
                       {{"comma", ','}, {",", ','}, {"semicolon", ';'}, {";", ';'}, {"tab", '\t'}});
    } else if (reader.Option("--skip-lines")) {
      spec.skip_lines = static_cast<int>(reader.Integer(0, 100000));
    } else if (reader.Option("--data-set")) {
      spec.data_set = reader.Text();
    } else if (reader.Option("--material")) {
      spec.material = reader.Text();
    } else if (reader.Option("--specimen-preparation")) {
      spec.specimen_preparation = reader.Text();
    } else if (reader.Option("--source")) {
      spec.source = reader.Text();
    } else if (reader.Option("--licence")) {
      spec.licence = reader.Text();
    } else if (reader.Option("--attribution")) {
      spec.attribution = reader.Text();
    } else if (reader.Option("--note")) {
      spec.notes.push_back(reader.Text());
    } else if (reader.Flag("--replace")) {
      replace = true;
    } else if (reader.Positional(&positional)) {
      if (!spec.source_path.empty()) {
        throw ConfigError("import-lab: one file at a time ('" + CutForMessage(spec.source_path) +
                          "' and '" + CutForMessage(positional) + "')");
      }
      spec.source_path = positional;
    } else {
      reader.Unknown();
    }
  }
  if (spec.source_path.empty())
    throw ConfigError("import-lab: needs a file: " + std::string(kUsage));
  if (out.empty()) throw ConfigError("import-lab: --out <dir> is required");

  const std::string source_text = ReadInputFile(spec.source_path, "lab export");
  std::vector<std::string> warnings;
  const LabTest test = ImportLabTest(spec, source_text, &warnings);
  for (const std::string& warning : warnings) {
    std::fprintf(stderr, "triaxcal import-lab: warning: %s\n", warning.c_str());
  }
  const std::string metadata = WriteLabTest(test, out, replace);
  std::printf("import-lab: %s (%s, %s kPa, %zu rows; columns:", metadata.c_str(),
              DrainageName(test.drainage), FormatValue(test.confining_kPa).c_str(),
              test.axial_strain_pct.size());
  for (const auto& item : test.columns) std::printf(" %s", item.first.c_str());
  std::printf(")\nuse it in a calibration job: {\"lab_metadata\": \"%s\"}\n", metadata.c_str());
  return 0;
}

}  // namespace triaxcal::calibrate
