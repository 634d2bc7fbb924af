// File and process helpers shared by the tests of tests/calibrate/ that write files or run the
// triaxcal executable (run_command, calibrate_command, sweep, batch, run_outputs): a temporary
// directory per test, reading a whole file, and running `triaxcal <args>` with its output
// captured. They were copied into each of those files; one copy keeps them alike (same exit-code
// decoding, same clean-up) and lets a fix reach every test at once.
//
// Header-only: every test file is its own translation unit of the one test binary
// (CMakeLists.txt), so the functions are inline.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace triaxcal::calibrate::testing {

// The triaxcal executable built with the tests (CMakeLists.txt defines TRIAXCAL_BINARY).
inline const std::string kBinary = TRIAXCAL_BINARY;

// The rows of a plain CSV text (no quoted commas: the tables triaxcal writes), each as column
// -> cell text, in file order.
inline std::vector<std::map<std::string, std::string>> CsvRows(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream h(line);
  for (std::string cell; std::getline(h, cell, ',');) header.push_back(cell);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream r(line);
    std::map<std::string, std::string> row;
    std::string cell;
    for (std::size_t k = 0; k < header.size() && std::getline(r, cell, ','); ++k) {
      row[header[k]] = cell;
    }
    rows.push_back(row);
  }
  return rows;
}

// The whole content of a file; "" when it cannot be read (a missing output reads as empty, so a
// comparison fails with both texts shown rather than throwing).
inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// A fresh, empty temporary directory, removed again (with everything in it) at scope exit. Its
// name holds the process id and a per-process counter, so that tests run in parallel by ctest
// (one process each) or one after the other in a single process never share a directory; `name`
// is only there to tell the directories apart when one is left behind by a crash.
class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    static std::atomic<int> counter{0};
    path_ =
        std::filesystem::temp_directory_path() / ("triaxcal_test_" + std::to_string(::getpid()) +
                                                  "_" + std::to_string(counter++) + "_" + name);
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;  // a destructor must not throw; a leftover directory is harmless
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

  // Writes `text` to the file `name` in the directory and returns the file's path.
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
    return (path_ / name).string();
  }

  // Every file and folder below the directory, relative to it (any order).
  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(path_)) {
      names.push_back(std::filesystem::relative(entry.path(), path_).string());
    }
    return names;
  }

 private:
  std::filesystem::path path_;
};

// The exit status of a command run through std::system: its exit code, or -1 when it did not
// exit normally (killed by a signal).
// A calibration of friction alone against one lab test, one evaluation on ~140 spheres sheared
// to 1 % (well under a second), no identifiability: for tests of what `calibrate` does around
// the fit rather than of the fit.
inline nlohmann::json OneEvaluationCalibrationJob(const std::string& lab_metadata) {
  return {{"simulation",
           {{"sample",
             {{"diameter_mm", 10},
              {"height_mm", 20},
              {"porosity", 0.45},
              {"generation_friction", 0.3}}},
            {"test", {{"axial_strain_end_pct", 1}, {"measurement_radius_mm", 4}}}}},
          {"conditions", {{{"lab_metadata", lab_metadata}}}},
          {"parameters", {{"friction", {{"initial", 0.5}, {"lower", 0.2}, {"upper", 0.9}}}}},
          {"optimizer", {{"global_algorithm", nullptr}, {"max_evaluations", 1}}},
          {"identifiability", {{"enabled", false}}}};
}

inline int ExitCode(int system_status) {
  return WIFEXITED(system_status) ? WEXITSTATUS(system_status) : -1;
}

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Runs `triaxcal <args>` with stdout and stderr captured separately in files of `dir`
// (stdout.txt, stderr.txt; not a terminal, so no progress line) and stdin from /dev/null.
inline Outcome RunTriaxcal(const TempDir& dir, const std::string& args) {
  const std::filesystem::path out = dir.path() / "stdout.txt", err = dir.path() / "stderr.txt";
  const std::string command =
      kBinary + " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  Outcome outcome;
  outcome.exit_code = ExitCode(std::system(command.c_str()));
  outcome.out = ReadText(out);
  outcome.err = ReadText(err);
  return outcome;
}

// Runs `triaxcal <args>` with stdout and stderr together in the file `log` and stdin from
// /dev/null; returns the exit code (-1 when it did not exit normally).
inline int RunTriaxcalToLog(const std::string& args, const std::filesystem::path& log) {
  const std::string command = kBinary + " " + args + " >" + log.string() + " 2>&1 </dev/null";
  return ExitCode(std::system(command.c_str()));
}

// Starts `triaxcal <args>` as a child process (stdout to /dev/null, stderr to `err`, stdin
// untouched) and returns its pid without waiting, for the tests that signal a running command.
inline pid_t StartTriaxcal(const std::vector<std::string>& args,
                           const std::string& err = "/dev/null") {
  const pid_t child = ::fork();
  if (child == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen(err.c_str(), "w", stderr);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(kBinary.c_str()));
    for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
    argv.push_back(nullptr);
    ::execv(kBinary.c_str(), argv.data());
    ::_exit(127);
  }
  return child;
}

}  // namespace triaxcal::calibrate::testing
