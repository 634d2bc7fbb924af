// `triaxcal run <test.json> --out <dir> [--threads N] [--quiet]`: one consolidated triaxial test
// per confining pressure of the job (calibrate/job/config.h), outputs as in
// calibrate/output/run_outputs.h, field snapshots as in calibrate/output/fields_output.h, the
// consolidated packing as in calibrate/output/packing_output.h.
//
// Order, so that bad input writes nothing: parse the command line and the job, build and validate
// every run's kernel options, check <dir> (absent or empty), and only then create <dir> and write
// resolved.json. Exit codes: 0 all runs completed; 1 a run failed physically (its status and
// message on stderr; the other pressures still run); 2 bad input (ConfigError, from main);
// 130, 143 or 129 stopped by Ctrl-C, SIGTERM or SIGHUP (calibrate/commands/interrupt.h; the run in
// progress keeps its curve so far, status "stopped").

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include "calibrate/commands/commands.h"
#include "calibrate/commands/interrupt.h"
#include "calibrate/commands/run_progress.h"
#include "calibrate/distributed/ranks.h"
#include "calibrate/job/config.h"
#include "calibrate/output/fields_output.h"
#include "calibrate/output/packing_output.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/core/error.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {
namespace {

constexpr int kExitCompleted = 0;
constexpr int kExitRunFailed = 1;
// A stop request exits InterruptGuard::ExitCode(): 128 + the signal.

// Refuses an --out that is a file or a non-empty directory (outputs of two runs must not mix),
// before anything is written.
void CheckOutputDirectory(const std::string& out) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(out, error);
  if (!std::filesystem::exists(status)) return;
  if (!std::filesystem::is_directory(status)) {
    throw ConfigError("run --out " + out + ": exists and is not a directory");
  }
  if (!std::filesystem::is_empty(out, error) || error) {
    throw ConfigError("run --out " + out +
                      ": directory is not empty (choose a new one or empty it; outputs of "
                      "different runs must not mix)");
  }
}

std::string Optional(const std::optional<double>& value, const char* format) {
  if (!value) return "-";
  char text[32];
  std::snprintf(text, sizeof text, format, *value);
  return text;
}

void PrintTable(const std::vector<PeakRow>& rows,
                const std::vector<kernel::TriaxialResult>& results, const std::string& out,
                bool series) {
  std::printf("%13s  %-22s %9s %8s %10s %10s %8s %10s %10s %8s\n", "confining_kPa", "status",
              "particles", "porosity", "peak_q_kPa", "eps_peak_%", "E50_MPa", "resid_q_kPa",
              "eps_v_end_%", "wall_s");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const CurveMetrics& m = rows[i].metrics;
    const kernel::TriaxialResult& r = results[i];
    std::printf(
        "%13g  %-22s %9ld %8s %10s %10s %8s %10s %10s %8.1f\n", rows[i].confining_kPa,
        rows[i].status.c_str(), r.particles,
        r.porosity_consolidated > 0 ? Optional(r.porosity_consolidated, "%.4f").c_str() : "-",
        Optional(m.peak_deviator_kPa, "%.1f").c_str(),
        Optional(m.axial_strain_at_peak_pct, "%.2f").c_str(), Optional(m.E50_MPa, "%.2f").c_str(),
        Optional(m.residual_deviator_kPa, "%.1f").c_str(),
        Optional(m.final_volumetric_strain_pct, "%.3f").c_str(), r.wall_time_s);
  }
  if (series) {
    const nlohmann::ordered_json fit = MohrCoulombJson(rows, rows.size());
    if (fit["fitted"].get<bool>()) {
      std::printf("Mohr-Coulomb of the peaks: c = %.1f kPa, phi = %.2f deg, R^2 = %.4f (%s)\n",
                  fit["cohesion_kPa"].get<double>(), fit["friction_angle_deg"].get<double>(),
                  fit["r_squared"].get<double>(), fit["note"].get<std::string>().c_str());
    } else {
      std::printf("Mohr-Coulomb of the peaks: %s\n", fit["note"].get<std::string>().c_str());
    }
  }
  std::printf("outputs in %s\n", out.c_str());
}

struct RunArguments {
  std::string job_path, out;
  int threads = -1;  // -1: the job's engine.threads
  bool quiet = false;
};

int Run(const RunArguments& arguments) {
  const std::string& job_path = arguments.job_path;
  const std::string& out = arguments.out;
  const int threads = arguments.threads;
  const bool quiet = arguments.quiet;

  // 1. Everything that can be refused, refused before anything is written.
  RunConfig config = LoadRunConfig(job_path);
  if (threads > 0) config.base.engine.threads = threads;
  const std::size_t runs = config.confining_stresses.size();
  const bool series = runs > 1;
  std::vector<kernel::TriaxialOptions> options;
  std::set<std::string> folders;
  for (std::size_t i = 0; i < runs; ++i) {
    try {
      options.push_back(OptionsForConfining(config, i));
      options.back().Validate();
    } catch (const ConfigError& error) {
      throw ConfigError(job_path + ": " + error.what());
    }
    const std::string folder = ConfiningFolderName(config.confining_stresses[i]);
    if (series && !folders.insert(folder).second) {
      throw ConfigError(job_path + ": test.confining_kPa: two pressures share the folder " +
                        folder);
    }
  }
  CheckOutputDirectory(out);
  const bool created_out = !std::filesystem::exists(out);
  distributed::Barrier();  // every rank has looked at --out before rank 0 writes into it
  std::error_code error;
  std::filesystem::create_directories(out, error);
  if (error) throw ConfigError("run --out " + out + ": cannot create: " + error.message());
  const std::filesystem::path out_dir(out);
  // The claim of the folder: the empty check above and this file's creation are not one step,
  // so two runs started together on one --out could both pass the check; only one creates
  // resolved.json (before: one of them failed on a rename race with exit 1).
  if (!WriteNewFileAtomically(
          {(out_dir / "resolved.json").string(), ResolvedJson(config).dump(2) + "\n"})) {
    throw ConfigError("run --out " + out +
                      ": another run started in this directory (its resolved.json appeared "
                      "while this one started); choose a new one");
  }

  // 2. The runs; field snapshots go to <run folder>/fields/ as they are taken, the packing
  // just before shearing to <run folder>/packing/ (calibrate/output/packing_output.h).
  for (std::size_t i = 0; i < runs; ++i) {
    const std::filesystem::path run_dir =
        series ? out_dir / ConfiningFolderName(config.confining_stresses[i]) : out_dir;
    options[i].on_consolidated = PackingWriter((run_dir / "packing").string());
    if (options[i].snapshot_strains.empty()) continue;
    options[i].on_snapshot = FieldSnapshotWriter((run_dir / "fields").string(),
                                                 options[i].snapshot_strains, config.field_formats);
  }
  const kernel::Drainage drainage = config.base.drainage;
  RunProgress progress(ProgressModeFor(quiet), runs);
  InterruptGuard interrupt;
  std::vector<PeakRow> rows;
  std::vector<kernel::TriaxialResult> results;
  std::vector<std::string> failures;
  bool stopped = false;
  for (std::size_t i = 0; i < runs && !stopped; ++i) {
    if (InterruptGuard::StopRequested()) {  // a stop request between two runs
      stopped = true;
      break;
    }
    const double confining = config.confining_stresses[i];
    progress.StartRun(i, confining / 1000.0);
    kernel::TriaxialResult result;
    try {
      result = kernel::RunTriaxialTest(options[i], [&](const kernel::TriaxialProgress& p) {
        progress.Update(p);
        return !InterruptGuard::StopRequested();
      });
    } catch (const ConfigError& kernel_error) {
      // Bad input only the kernel can see (e.g. engine.time_step_s above the critical step of
      // the generated sample): before the first run's outputs, leave nothing behind either.
      progress.Clear();
      if (i == 0) {
        std::filesystem::remove(out_dir / "resolved.json", error);
        if (created_out) std::filesystem::remove(out_dir, error);
      }
      throw ConfigError(job_path + ": " + kernel_error.what());
    }
    progress.EndRun();
    if (InterruptGuard::StopRequested() && result.status != kernel::TriaxialStatus::kCompleted) {
      // The kernel may report a stop outside shearing as another status (the consolidation loop
      // returns "did not converge" when the observer says stop); the command knows better.
      if (result.status != kernel::TriaxialStatus::kStopped) {
        result.message = std::string("stopped on request (") + InterruptGuard::StopSignalName() +
                         "); kernel status was " + kernel::TriaxialStatusName(result.status) +
                         ": " + result.message;
        result.status = kernel::TriaxialStatus::kStopped;
      }
    }
    stopped = result.status == kernel::TriaxialStatus::kStopped;
    for (const std::string& warning : result.warnings) {
      std::fprintf(stderr, "triaxcal run: warning (%s kPa): %s\n",
                   FormatValue(confining / 1000.0).c_str(), warning.c_str());
    }
    WriteRunFiles(series ? (out_dir / ConfiningFolderName(confining)).string() : out, result,
                  drainage, confining);
    if (!stopped && result.status != kernel::TriaxialStatus::kCompleted) {
      failures.push_back("run at " + FormatValue(confining / 1000.0) + " kPa failed (" +
                         kernel::TriaxialStatusName(result.status) + "): " + result.message);
    }
    rows.push_back(MakePeakRow(result, drainage, confining));
    result.curve.clear();  // the table needs only the counts
    results.push_back(std::move(result));
  }
  if (series) WriteSeriesFiles(out, rows, runs);

  // 3. Report.
  if (!quiet) PrintTable(rows, results, out, series);
  for (const std::string& failure : failures)
    std::fprintf(stderr, "triaxcal run: %s\n", failure.c_str());
  if (stopped) {
    std::fprintf(stderr,
                 "triaxcal run: stopped on request; the outputs in %s are marked "
                 "incomplete (status \"stopped\")\n",
                 out.c_str());
    return InterruptGuard::ExitCode();
  }
  return failures.empty() ? kExitCompleted : kExitRunFailed;
}

}  // namespace

CommandAction DeclareRunCommand(CLI::App* app) {
  auto arguments = std::make_shared<RunArguments>();
  DescribeCommand(app, "run the triaxial tests of a job file",
                  "triaxcal run experiments/quick.json --out out/quick --threads 2");
  app->add_option("job-file", arguments->job_path,
                  "a run job (experiments/README.md, \"Schema\"); one test per\n"
                  "confining pressure")
      ->required()
      ->type_name("FILE");
  AddOutOption(app, &arguments->out,
               "output folder, new or empty: curve.csv, summary.json, fields/ (one\n"
               "subfolder per pressure when there are several)");
  AddThreadsOption(app, &arguments->threads,
                   "threads per run, 1 to 1024 (default: the job's engine.threads,\n"
                   "0 there = all cores)");
  AddQuietFlag(app, &arguments->quiet, "no progress line");
  return [arguments] { return Run(*arguments); };
}

int RunRunCommand(const std::vector<std::string>& args) {
  return RunCommandLine("run", DeclareRunCommand, args);
}

}  // namespace triaxcal::calibrate
