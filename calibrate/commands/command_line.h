// The pieces every subcommand's command line shares (CLI11): how a command file declares its
// options, the checks and wording they have in common, and the parse of an argument list for
// `batch`, which runs its jobs through the same declarations as the command line does.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace triaxcal::calibrate {

// What runs a subcommand once its command line is parsed into the values its declaration bound:
// returns the exit code; bad input throws ConfigError (exit 2).
using CommandAction = std::function<int()>;

// Declares a subcommand on `app` (its one-line description, options and example) and returns its
// action. Each command file has one (commands.h); main.cpp only adds them to the `triaxcal` app.
using CommandDeclaration = CommandAction (*)(CLI::App* app);

// Sets what every subcommand's help shows beside its options: the one-line `summary` (also
// listed by `triaxcal --help`) and `example`, one command line (continuation lines may follow,
// indented), under "example:". Options given twice keep the last value, as before CLI11.
void DescribeCommand(CLI::App* app, const std::string& summary, const std::string& example);

// An integer in [lo, hi], all of the text: "--threads: must be an integer in [1, 1024], not '0'".
CLI::Validator IntegerIn(long lo, long hi);

// The options of the long-running commands. --out DIR (required); --threads N (1 to 1024, as a
// job's threads: a batch job's "threads" reaches the command as --threads); --quiet.
CLI::Option* AddOutOption(CLI::App* app, std::string* out, const std::string& description);
CLI::Option* AddThreadsOption(CLI::App* app, int* threads, const std::string& description);
CLI::Option* AddQuietFlag(CLI::App* app, bool* quiet, const std::string& description);
// --run-timeout SECONDS (> 0): BatchOptions::run_timeout_s, the limit on one triaxial run.
CLI::Option* AddRunTimeoutOption(CLI::App* app, double* seconds);

// An option that may be given once or more, each time with one value, all kept in order
// (import-lab's --map and --note).
CLI::Option* AddRepeatedOption(CLI::App* app, const std::string& name,
                               std::vector<std::string>* values, const std::string& description);

// What a bad command line of subcommand `name` gets on stderr after "triaxcal <name>: " (exit 2):
// CLI11's message, which names the argument and the value, or for an argument nothing takes
// "unknown argument '--colour'" (the first of those `app`, the subcommand's app, has left over),
// and where the options are listed. `name` "" is the top level (no subcommand).
std::string ParseErrorMessage(const std::string& name, const CLI::App& app,
                              const CLI::ParseError& error);

// Runs subcommand `name` on `args` (the arguments after its name) as `triaxcal <name> args...`
// does: for `batch`, whose jobs run in a child process through this entry point. --help prints
// the help and returns 0; a bad argument throws ConfigError with ParseErrorMessage's text.
int RunCommandLine(const std::string& name, CommandDeclaration declare,
                   const std::vector<std::string>& args);

}  // namespace triaxcal::calibrate
