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
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/commands/commands.h"
#include "calibrate/io/input_file.h"
#include "calibrate/lab/lab_import.h"
#include "calibrate/lab/lab_writer.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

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

struct ImportArguments {
  LabImportSpec spec;
  std::string out;
  bool replace = false;
  std::vector<std::string> mappings;  // "--map C=NAME", in the order given
  // Named choices, turned into the spec's values after the parse (Choice names the allowed
  // ones); unset when not given.
  std::optional<std::string> drainage, strain_unit, stress_unit, volumetric_sign, delimiter;
};

// The spec the parsed command line describes.
LabImportSpec Spec(const ImportArguments& arguments) {
  LabImportSpec spec = arguments.spec;
  if (arguments.drainage) {
    spec.drainage =
        Choice<Drainage>("--drainage", *arguments.drainage,
                         {{"drained", Drainage::kDrained}, {"undrained", Drainage::kUndrained}});
  }
  if (arguments.strain_unit) {
    spec.strain_unit =
        Choice<StrainUnit>("--strain-unit", *arguments.strain_unit,
                           {{"pct", StrainUnit::kPercent}, {"fraction", StrainUnit::kFraction}});
  }
  if (arguments.stress_unit) {
    spec.stress_unit = Choice<StressUnit>("--stress-unit", *arguments.stress_unit,
                                          {{"kPa", StressUnit::kKilopascal},
                                           {"MPa", StressUnit::kMegapascal},
                                           {"Pa", StressUnit::kPascal}});
  }
  if (arguments.volumetric_sign) {
    spec.dilation_positive =
        Choice<bool>("--volumetric-strain-positive", *arguments.volumetric_sign,
                     {{"compression", false}, {"dilation", true}});
  }
  if (arguments.delimiter) {
    spec.delimiter =
        Choice<char>("--delimiter", *arguments.delimiter,
                     {{"comma", ','}, {",", ','}, {"semicolon", ';'}, {";", ';'}, {"tab", '\t'}});
  }
  for (const std::string& mapping : arguments.mappings) AddMapping(mapping, &spec);
  return spec;
}

int Import(const ImportArguments& arguments) {
  const LabImportSpec spec = Spec(arguments);
  const std::string& out = arguments.out;
  const std::string source_text = ReadInputFile(spec.source_path, "lab export");
  std::vector<std::string> warnings;
  const LabTest test = ImportLabTest(spec, source_text, &warnings);
  for (const std::string& warning : warnings) {
    std::fprintf(stderr, "triaxcal import-lab: warning: %s\n", warning.c_str());
  }
  const std::string metadata = WriteLabTest(test, out, arguments.replace);
  std::printf("import-lab: %s (%s, %s kPa, %zu rows; columns:", metadata.c_str(),
              DrainageName(test.drainage), FormatValue(test.confining_kPa).c_str(),
              test.axial_strain_pct.size());
  for (const auto& item : test.columns) std::printf(" %s", item.first.c_str());
  std::printf(")\nuse it in a calibration job: {\"lab_metadata\": \"%s\"}\n", metadata.c_str());
  return 0;
}

// A number option whose value goes to `target` (unset when the option is not given).
void AddNumberOption(CLI::App* app, const std::string& name, std::optional<double>* target,
                     const std::string& value_name, const std::string& description) {
  app->add_option_function<double>(
         name, [target](const double& value) { *target = value; }, description)
      ->type_name(value_name);
}

// A text option whose value goes to `target`.
void AddTextOption(CLI::App* app, const std::string& name, std::optional<std::string>* target,
                   const std::string& value_name, const std::string& description) {
  app->add_option_function<std::string>(
         name, [target](const std::string& value) { *target = value; }, description)
      ->type_name(value_name);
}

}  // namespace

CommandAction DeclareImportLabCommand(CLI::App* app) {
  auto arguments = std::make_shared<ImportArguments>();
  LabImportSpec& spec = arguments->spec;
  DescribeCommand(app, "convert your own lab test (a CSV export) for calibrate and predict",
                  "triaxcal import-lab cid_100.csv --out my_lab --test-id CID-100 --drainage "
                  "drained\n"
                  "    --confining-kPa 100 --void-ratio 0.72 --strain-unit fraction --stress-unit "
                  "MPa\n"
                  "    --map axial_strain_pct=eps_a --map deviator_kPa=q --map "
                  "volumetric_strain_pct=eps_v");
  app->add_option("csv-file", spec.source_path,
                  "the test as the lab exported it: a header line naming the\n"
                  "columns, then one row per sample, in loading order")
      ->required()
      ->type_name("FILE");
  AddOutOption(app, &arguments->out,
               "output folder (created if needed): <ID>.json and <ID>.csv, the\n"
               "triaxcal-lab-test/1 format (data/lab/README.md)");
  app->add_option("--test-id", spec.test_id,
                  "required: the test's name and file names (letters, digits, . _ -)")
      ->type_name("ID");
  AddTextOption(app, "--drainage", &arguments->drainage, "D", "required: drained or undrained");
  AddNumberOption(app, "--confining-kPa", &spec.confining_kPa, "P",
                  "required: effective confining stress at the start of shearing,\n"
                  "kPa");
  AddRepeatedOption(app, "--map", &arguments->mappings,
                    "format column C from the file's column NAME (repeat):\n"
                    "axial_strain_pct and deviator_kPa always, volumetric_strain_pct\n"
                    "(drained) or excess_pore_pressure_kPa (undrained); optional\n"
                    "mean_effective_kPa, void_ratio. Unmapped columns are ignored")
      ->type_name("C=NAME");
  AddTextOption(app, "--strain-unit", &arguments->strain_unit, "U",
                "pct (default) or fraction, of the strain columns");
  AddTextOption(app, "--stress-unit", &arguments->stress_unit, "U",
                "kPa (default), MPa or Pa, of the stress columns");
  AddTextOption(app, "--volumetric-strain-positive", &arguments->volumetric_sign, "S",
                "compression (default) or dilation: the file's sign");
  AddTextOption(app, "--delimiter", &arguments->delimiter, "D",
                "comma (default), semicolon or tab");
  app->add_option("--skip-lines", spec.skip_lines,
                  "lines before the header (a logger's preamble), 0 to 100000\n"
                  "(default 0)")
      ->type_name("N")
      ->check(IntegerIn(0, 100000));
  AddNumberOption(app, "--void-ratio", &spec.void_ratio, "E",
                  "initial void ratio e0 (optional; a density_map needs e0 or Dr)");
  AddNumberOption(app, "--relative-density-pct", &spec.relative_density_pct, "D",
                  "initial relative density Dr, %");
  AddNumberOption(app, "--dry-density-g-cm3", &spec.dry_density_g_cm3, "R",
                  "initial dry density, g/cm3 (with --specific-gravity: e0 derived\n"
                  "when not given)");
  AddNumberOption(app, "--specific-gravity", &spec.specific_gravity, "G",
                  "specific gravity of the solids Gs");
  AddNumberOption(app, "--mean-effective-initial-kPa", &spec.mean_effective_initial_kPa, "P",
                  "p' at the start of shearing (default: the first\n"
                  "mean_effective_kPa, else --confining-kPa)");
  const std::string metadata = "optional metadata (default \"private, not stated\")";
  app->add_option("--material", spec.material, metadata)->type_name("TEXT");
  app->add_option("--specimen-preparation", spec.specimen_preparation, metadata)->type_name("TEXT");
  app->add_option("--data-set", spec.data_set, "optional metadata (default \"private\")")
      ->type_name("TEXT");
  app->add_option("--source", spec.source, metadata)->type_name("TEXT");
  app->add_option("--licence", spec.licence, metadata)->type_name("TEXT");
  app->add_option("--attribution", spec.attribution, metadata)->type_name("TEXT");
  AddRepeatedOption(app, "--note", &spec.notes, "a note on the test (repeat for several)")
      ->type_name("TEXT");
  app->add_flag("--replace", arguments->replace, "overwrite <ID>.json and <ID>.csv if they exist");
  return [arguments] { return Import(*arguments); };
}

}  // namespace triaxcal::calibrate
