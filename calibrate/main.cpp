// The triaxcal command: routes subcommands. Each subcommand declares its command line and lives in
// its own file under calibrate/commands/ (commands.h); this file only adds them to the CLI11 app,
// answers help and version, and maps errors to exit codes.
//   exit 0: success; 1: a run finished but failed (physics/servo); 2: bad input (a bad command
//   line, or ConfigError); 130 / 143 / 129: stopped by Ctrl-C / SIGTERM / SIGHUP (run, sweep,
//   calibrate, predict, batch).
#include <fcntl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "calibrate/commands/commands.h"
#include "calibrate/distributed/ranks.h"
#include "calibrate/output/build_info.h"
#include "kernel/core/error.h"
#include "kernel/core/simd_path.h"

namespace {

using triaxcal::calibrate::CommandAction;
using triaxcal::calibrate::CommandDeclaration;

constexpr int kExitBadInput = 2;

struct Subcommand {
  const char* name;
  CommandDeclaration declare;
};

const Subcommand kSubcommands[] = {
    {"run", triaxcal::calibrate::DeclareRunCommand},
    {"sweep", triaxcal::calibrate::DeclareSweepCommand},
    {"calibrate", triaxcal::calibrate::DeclareCalibrateCommand},
    {"predict", triaxcal::calibrate::DeclarePredictCommand},
    {"import-lab", triaxcal::calibrate::DeclareImportLabCommand},
    {"batch", triaxcal::calibrate::DeclareBatchCommand},
    {"bench", triaxcal::calibrate::DeclareBenchCommand},
};

// `triaxcal --version`: the version, then the build (calibrate/output/build_info.h).
std::string VersionText() {
  const triaxcal::calibrate::BuildInfo build = triaxcal::calibrate::CurrentBuild();
  return "triaxcal " + build.version + "\nbuild: " + triaxcal::calibrate::BuildInfoLine();
}

// The top level's own help: app.help() would show the selected subcommand's (here `help`'s).
std::string TopLevelHelp(const CLI::App& app) {
  return app.get_formatter()->make_help(&app, app.get_name(), CLI::AppFormatMode::Normal);
}

}  // namespace

// The ranks of an MPI job other than 0 say nothing (rank 0 prints the job's progress and
// results) unless they fail alone: their own error goes to the stderr they were started with.
int g_rank_stderr = -1;

void SilenceRanksButRoot() {
  if (triaxcal::calibrate::distributed::IsRoot()) return;
  std::fflush(stdout);
  std::fflush(stderr);
  g_rank_stderr = ::dup(STDERR_FILENO);
  const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (null < 0) return;
  ::dup2(null, STDOUT_FILENO);
  ::dup2(null, STDERR_FILENO);
  ::close(null);
}

// A command's failure in an MPI job ends every rank (a rank left waiting for the others would
// hang). Every rank usually fails alike (a bad job file): rank 0 reports it and ends the job; the
// others wait a moment, so that only a failure of their own is printed, with their rank.
[[noreturn]] void EndJobWith(int exit_code, const std::string& message) {
  namespace distributed = triaxcal::calibrate::distributed;
  if (distributed::IsRoot()) {
    std::fputs(message.c_str(), stderr);
    std::fflush(stderr);
  } else {
    std::this_thread::sleep_for(std::chrono::seconds(2));
    const std::string line = "rank " + std::to_string(distributed::Rank()) + ": " + message;
    if (g_rank_stderr >= 0 && ::write(g_rank_stderr, line.data(), line.size()) < 0) {
      // nothing more to do: the job ends below either way
    }
  }
  distributed::AbortJob(exit_code);
}

int Fail(int exit_code, const std::string& message) {
  if (triaxcal::calibrate::distributed::Distributed()) EndJobWith(exit_code, message);
  std::fputs(message.c_str(), stderr);
  return exit_code;
}

int main(int argc, char** argv) {
  triaxcal::calibrate::distributed::Session mpi(&argc, &argv);
  SilenceRanksButRoot();
  CLI::App app(
      "triaxcal: DEM triaxial tests, sweeps and calibration of micro-parameters to lab "
      "curves",
      "triaxcal");
  app.set_version_flag("--version", VersionText, "the version and the build, and exit");
  app.footer(
      "`triaxcal help <command>` or `triaxcal <command> --help`: the command's options.\n"
      "exit codes: 0 done; 1 a run finished but failed; 2 bad input; 130, 143, 129 stopped by\n"
      "Ctrl-C, SIGTERM, SIGHUP (the resumable commands continue when run again).\n"
      "environment: TRIAXCAL_SIMD=portable|avx2-fma|avx512 the kernel's loops for that\n"
      "instruction set (default auto: the fastest this CPU has; the same results).");
  // One subcommand per call: an argument after it that names another one (a job folder called
  // "run") is then its argument, not a second command.
  app.require_subcommand(0, 1);
  std::vector<std::pair<CLI::App*, CommandAction>> commands;
  for (const Subcommand& s : kSubcommands) {
    CLI::App* command = app.add_subcommand(s.name);
    commands.emplace_back(command, s.declare(command));
  }
  CLI::App* help = app.add_subcommand("help", "this list, or a command's options");
  std::string help_topic;
  help->add_option("command", help_topic, "the command whose options to print");
  CLI::App* version = app.add_subcommand("version", "the version and the build (also --version)");

  if (argc < 2) {
    std::fputs(TopLevelHelp(app).c_str(), stderr);
    return kExitBadInput;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == 0) return app.exit(error);  // --help, --version
    const std::vector<CLI::App*> selected = app.get_subcommands();
    if (!selected.empty()) {
      const std::string name = selected.front()->get_name();
      std::fprintf(stderr, "triaxcal %s: %s\n", name.c_str(),
                   triaxcal::calibrate::ParseErrorMessage(name, *selected.front(), error).c_str());
    } else if (argv[1][0] != '-') {
      std::fprintf(stderr, "triaxcal: unknown command '%s' (triaxcal --help: the commands)\n",
                   argv[1]);
    } else {
      std::fprintf(stderr, "triaxcal: %s\n",
                   triaxcal::calibrate::ParseErrorMessage("", app, error).c_str());
    }
    return kExitBadInput;
  }

  if (version->parsed()) {
    std::printf("%s\n", VersionText().c_str());
    return 0;
  }
  if (help->parsed()) {
    if (help_topic.empty()) {
      std::fputs(TopLevelHelp(app).c_str(), stdout);
      return 0;
    }
    for (const auto& [command, action] : commands) {
      if (command->get_name() != help_topic) continue;
      std::fputs(command->help(app.get_name()).c_str(), stdout);
      return 0;
    }
    std::fprintf(stderr, "triaxcal help: unknown command '%s' (triaxcal --help: the commands)\n",
                 help_topic.c_str());
    return kExitBadInput;
  }
  for (const auto& [command, action] : commands) {
    if (!command->parsed()) continue;
    const std::string name = command->get_name();
    try {
      // Reads TRIAXCAL_SIMD now, so that a bad value fails before any work, not inside a run.
      triaxcal::kernel::FastestSimdPath();
      const int code = action();
      // Stopped by a signal (130, 143, 129): in an MPI job the other ranks may already wait for
      // the next runs; the job ends here, with this code (the journal resumes it).
      if (code > 128 && triaxcal::calibrate::distributed::Distributed()) {
        triaxcal::calibrate::distributed::AbortJob(code);
      }
      return code;
    } catch (const triaxcal::ConfigError& e) {
      return Fail(kExitBadInput, "triaxcal " + name + ": " + e.what() + "\n");
    } catch (const std::exception& e) {
      return Fail(1, "triaxcal " + name + ": error: " + e.what() + "\n");
    }
  }
  // Options alone (no command, no --help or --version): nothing to do.
  std::fputs(TopLevelHelp(app).c_str(), stderr);
  return kExitBadInput;
}
