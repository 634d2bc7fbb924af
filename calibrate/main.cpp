// The triaxcal command: dispatches subcommands. Each subcommand lives in its own file under
// calibrate/commands/; this file only routes, answers --help and --version, and maps errors to
// exit codes.
//   exit 0: success; 1: a run finished but failed (physics/servo); 2: bad input (ConfigError);
//   130 / 143 / 129: stopped by Ctrl-C / SIGTERM / SIGHUP (run, sweep, calibrate, predict, batch).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "calibrate/commands/commands.h"
#include "kernel/core/error.h"
#include "kernel/core/simd_path.h"

namespace {

struct Subcommand {
  const char* name;
  int (*run)(const std::vector<std::string>&);
  const char* summary;  // one line
  const char* usage;    // the synopsis and what each option does
};

const Subcommand kSubcommands[] = {
    {"run", triaxcal::calibrate::RunRunCommand, "run the triaxial tests of a job file",
     "usage: triaxcal run <test.json> --out <dir> [--threads N] [--quiet]\n"
     "  <test.json>   a run job (experiments/README.md, \"Schema\"); one test per confining\n"
     "                pressure\n"
     "  --out DIR     output folder: curve.csv, summary.json, fields/ (one subfolder per\n"
     "                pressure when there are several)\n"
     "  --threads N   threads per run (default: the job's engine.threads, 0 = all cores)\n"
     "  --quiet       no progress line\n"},
    {"sweep", triaxcal::calibrate::RunSweepCommand,
     "sensitivity sweep over micro-parameters, porosity, pressure (resumable)",
     "usage: triaxcal sweep <sweep.json> --out <dir> [--workers N] [--threads N] [--quiet]\n"
     "  <sweep.json>  a sweep job (experiments/README.md, \"Sweeps\")\n"
     "  --out DIR     output folder (new, empty, or this sweep's: it resumes)\n"
     "  --workers N   points run at once (default: from the cores)\n"
     "  --threads N   threads per point (default: from the cores)\n"
     "  --quiet       no progress lines\n"},
    {"calibrate", triaxcal::calibrate::RunCalibrateCommand,
     "fit DEM micro-parameters to lab (or synthetic twin) curves (resumable)",
     "usage: triaxcal calibrate <job.json> --out <dir> [--threads N] [--quiet]\n"
     "  <job.json>    a calibration job (experiments/README.md, \"Calibration\")\n"
     "  --out DIR     output folder (new, empty, or this job's: it resumes from journal.jsonl)\n"
     "  --threads N   cores to use (default: all)\n"
     "  --quiet       no progress lines\n"},
    {"predict", triaxcal::calibrate::RunPredictCommand,
     "run a finished calibration's parameters on other lab tests, scored",
     "usage: triaxcal predict <calibration-dir> <lab.json>... --out <dir> [--density NAME]\n"
     "                        [--threads N] [--quiet]\n"
     "  <calibration-dir>  the --out folder of a finished `triaxcal calibrate`\n"
     "  <lab.json>...      lab test metadata files (data/lab/...)\n"
     "  --out DIR          output folder: prediction_table.csv, fit/<test>/, ...\n"
     "  --density NAME     the calibrated density whose porosity the tests take (needed when\n"
     "                     the calibration has several densities and no density map)\n"
     "  --threads N        cores to use (default: all)\n"
     "  --quiet            no progress lines\n"},
    {"import-lab", triaxcal::calibrate::RunImportLabCommand,
     "convert your own lab test (a CSV export) for calibrate and predict",
     "usage: triaxcal import-lab <file.csv> --out <dir> --test-id ID --drainage drained|undrained\n"
     "                           --confining-kPa P --map axial_strain_pct=<column>\n"
     "                           --map deviator_kPa=<column> [--map ...] [options]\n"
     "  <file.csv>       the test as the lab exported it: a header line naming the columns,\n"
     "                   then one row per sample, in loading order\n"
     "  --out DIR        output folder (created if needed): <ID>.json and <ID>.csv, the\n"
     "                   triaxcal-lab-test/1 format (data/lab/README.md)\n"
     "  --test-id ID     the test's name and file names (letters, digits, . _ -)\n"
     "  --drainage D     drained or undrained\n"
     "  --confining-kPa P  effective confining stress at the start of shearing, kPa\n"
     "  --map C=NAME     format column C from the file's column NAME (repeat): axial_strain_pct\n"
     "                   and deviator_kPa always, volumetric_strain_pct (drained) or\n"
     "                   excess_pore_pressure_kPa (undrained); optional mean_effective_kPa,\n"
     "                   void_ratio. Unmapped columns are ignored\n"
     "  --strain-unit U  pct (default) or fraction, of the strain columns\n"
     "  --stress-unit U  kPa (default), MPa or Pa, of the stress columns\n"
     "  --volumetric-strain-positive S  compression (default) or dilation: the file's sign\n"
     "  --delimiter D    comma (default), semicolon or tab\n"
     "  --skip-lines N   lines before the header (a logger's preamble; default 0)\n"
     "  --void-ratio E | --relative-density-pct D | --dry-density-g-cm3 R --specific-gravity G\n"
     "                   the initial state (optional; a density_map needs e0 or Dr; e0 is\n"
     "                   derived from R and G when not given)\n"
     "  --mean-effective-initial-kPa P  p' at the start of shearing (default: the first\n"
     "                   mean_effective_kPa, else --confining-kPa)\n"
     "  --material, --specimen-preparation, --data-set, --source, --licence, --attribution,\n"
     "  --note TEXT      optional metadata (default \"private, not stated\"; data set\n"
     "                   \"private\")\n"
     "  --replace        overwrite <ID>.json and <ID>.csv if they exist\n"
     "example: triaxcal import-lab cid_100.csv --out my_lab --test-id CID-100 --drainage drained\n"
     "  --confining-kPa 100 --void-ratio 0.72 --strain-unit fraction --stress-unit MPa\n"
     "  --map axial_strain_pct=eps_a --map deviator_kPa=q --map volumetric_strain_pct=eps_v\n"},
    {"batch", triaxcal::calibrate::RunBatchCommand,
     "runs, sweeps and calibrations unattended (resumable)",
     "usage: triaxcal batch <jobs.json> --out <dir> [--quiet]\n"
     "  <jobs.json>   a batch list (experiments/README.md, \"Batches\")\n"
     "  --out DIR     output folder: one subfolder per job, batch_summary.csv\n"
     "  --quiet       no progress lines\n"},
    {"bench", triaxcal::calibrate::RunBenchCommand, "time the DEM kernel on the paper-size sample",
     "usage: triaxcal bench [--threads N] [--steps N] [--seed N] [--bonds]\n"
     "                      [--model linear|hertz] [--rolling-friction X] [--reference-loop]\n"
     "                      [--json]\n"
     "  --threads N           threads (default 1)\n"
     "  --steps N             steps timed (default 5000)\n"
     "  --seed N              the packing's seed\n"
     "  --bonds               contact bonds on every contact\n"
     "  --model M             contact law: linear (default) or hertz (Hertz-Mindlin)\n"
     "  --rolling-friction X  rolling resistance mu_r (default 0)\n"
     "  --reference-loop      the scalar reference loop instead of the kernel\n"
     "  --json                one JSON line instead of the table\n"},
};

void PrintUsage(std::FILE* out) {
  std::fprintf(out, "usage: triaxcal <command> [options]   (triaxcal %s)\ncommands:\n",
               TRIAXCAL_VERSION);
  for (const Subcommand& c : kSubcommands) std::fprintf(out, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(out,
               "  help       this text; `triaxcal help <command>` or `triaxcal <command> --help`:\n"
               "             the command's options\n"
               "  version    the version (also --version)\n"
               "environment:\n"
               "  TRIAXCAL_SIMD=portable|avx2-fma|avx512  the kernel's loops for that instruction\n"
               "             set (default auto: the fastest this CPU has; the same results)\n");
}

const Subcommand* Find(const std::string& name) {
  for (const Subcommand& c : kSubcommands) {
    if (name == c.name) return &c;
  }
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(stderr);
    return 2;
  }
  const std::string command = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  if (command == "--version" || command == "version") {
    std::printf("triaxcal %s\n", TRIAXCAL_VERSION);
    return 0;
  }
  if (command == "help" || command == "--help" || command == "-h") {
    if (args.empty()) {
      PrintUsage(stdout);
      return 0;
    }
    const Subcommand* c = Find(args.front());
    if (c == nullptr) {
      std::fprintf(stderr, "triaxcal help: unknown command '%s'\n", args.front().c_str());
      PrintUsage(stderr);
      return 2;
    }
    std::fputs(c->usage, stdout);
    return 0;
  }
  const Subcommand* c = Find(command);
  if (c == nullptr) {
    std::fprintf(stderr, "triaxcal: unknown command '%s'\n", command.c_str());
    PrintUsage(stderr);
    return 2;
  }
  if (std::find_if(args.begin(), args.end(),
                   [](const std::string& a) { return a == "--help" || a == "-h"; }) != args.end()) {
    std::fputs(c->usage, stdout);
    return 0;
  }
  try {
    // Reads TRIAXCAL_SIMD now, so that a bad value fails before any work, not inside a run.
    triaxcal::kernel::FastestSimdPath();
    return c->run(args);
  } catch (const triaxcal::ConfigError& e) {
    std::fprintf(stderr, "triaxcal %s: %s\n", command.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "triaxcal %s: error: %s\n", command.c_str(), e.what());
    return 1;
  }
}
