#include "calibrate/io/journal.h"

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "calibrate/fit/optimizer.h"

namespace triaxcal::calibrate {
namespace {

// A journal path in the temp directory, unique per process and test, removed afterwards.
class TempJournalPath {
 public:
  TempJournalPath() {
    static std::atomic<int> counter{0};
    path_ = (std::filesystem::temp_directory_path() /
             ("triaxcal_journal_test_" + std::to_string(::getpid()) + "_" +
              std::to_string(counter++) + ".jsonl"))
                .string();
    std::filesystem::remove(path_);
  }
  ~TempJournalPath() { std::filesystem::remove(path_); }
  const std::string& str() const { return path_; }

 private:
  std::string path_;
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::uint64_t Bits(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

// A journal with `count` records at x = (i, i / 3), value i * 0.1.
void WriteRecords(const std::string& path, int count) {
  Journal journal = Journal::Open(path, "job");
  for (int i = 0; i < count; ++i) {
    journal.Append({static_cast<double>(i), i / 3.0}, EvaluationOutcome{i * 0.1, "ok", {}}, 0.5);
  }
}

double Rosenbrock(const std::vector<double>& x) {
  const double a = x[1] - x[0] * x[0];
  const double b = 1.0 - x[0];
  return 100.0 * a * a + b * b;
}

// Rosenbrock with a payload, as a calibration objective would report per-condition misfits.
EvaluationOutcome RosenbrockOutcome(const std::vector<double>& x) {
  EvaluationOutcome outcome;
  outcome.value = Rosenbrock(x);
  outcome.payload = {{"valley", x[1] - x[0] * x[0]}, {"distance", 1.0 - x[0]}};
  return outcome;
}

const std::vector<double> kLower = {-2.0, -2.0};
const std::vector<double> kUpper = {2.0, 2.0};
const std::vector<double> kStart = {-1.2, 1.0};

// A stochastic global phase then BOBYQA: replay must hold for random and model-based methods.
OptimizerOptions ResumeOptions() {
  OptimizerOptions options;
  options.global_algorithm = OptimizerAlgorithm::kCrs2;
  options.global_max_evaluations = 150;
  options.local_algorithm = OptimizerAlgorithm::kBobyqa;
  options.max_evaluations = 500;
  options.relative_x_tolerance = 1e-10;
  options.seed = 7;
  return options;
}

// Thrown by the test objective to stand in for the process dying mid-evaluation.
struct SimulatedKill {};

}  // namespace

TEST_CASE("journal records round-trip bit for bit", "[calibrate][journal]") {
  TempJournalPath path;
  // Values JSON cannot carry exactly or at all: -0, a denormal, 0.1, inf and NaN.
  const std::vector<double> x0 = {-0.0, std::numeric_limits<double>::denorm_min(), 0.1};
  const std::vector<double> x1 = {1.0 / 3.0, -1e300, 2.5};
  const nlohmann::json payload = {{"confining_kPa", {100, 200}}, {"misfit", {0.25, 0.5}}};
  {
    Journal journal = Journal::Open(path.str(), "job-A");
    CHECK(journal.records().empty());
    CHECK(journal.discarded_lines() == 0);
    journal.Append(x0, EvaluationOutcome{0.1 + 0.2, "ok", payload}, 12.5);
    journal.Append(x1, EvaluationOutcome{HUGE_VAL, "servo-not-converged", {}}, 3.0);
    journal.Append(x1, EvaluationOutcome{std::nan(""), "nan-detected", nullptr}, 0.0);
  }
  Journal journal = Journal::Open(path.str(), "job-A");
  CHECK(journal.fingerprint() == "job-A");
  CHECK(journal.discarded_lines() == 0);
  REQUIRE(journal.records().size() == 3);
  const JournalRecord& first = journal.records()[0];
  CHECK(first.index == 0);
  REQUIRE(first.x.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) CHECK(Bits(first.x[i]) == Bits(x0[i]));
  CHECK(Bits(first.value) == Bits(0.1 + 0.2));
  CHECK(first.status == "ok");
  CHECK(first.wall_time_s == 12.5);
  CHECK(first.payload == payload);
  CHECK(journal.records()[1].index == 1);
  CHECK(journal.records()[1].value == HUGE_VAL);
  CHECK(journal.records()[1].status == "servo-not-converged");
  CHECK(std::isnan(journal.records()[2].value));

  // Lookups are exact: -0 is not 0, and one ulp away is another point.
  REQUIRE(journal.Find(x0) == &journal.records()[0]);
  CHECK(journal.Find({0.0, x0[1], x0[2]}) == nullptr);
  CHECK(journal.Find({x0[0], x0[1], std::nextafter(0.1, 1.0)}) == nullptr);
  // A repeated point finds its first record.
  CHECK(journal.Find(x1) == &journal.records()[1]);

  const JournalContents contents = ReadJournal(path.str());
  CHECK(contents.fingerprint == "job-A");
  CHECK(contents.records.size() == 3);
  CHECK(contents.discarded_lines == 0);
  // The file is JSON Lines: a header and one object per record.
  const std::vector<std::string> lines = Lines(ReadFile(path.str()));
  REQUIRE(lines.size() == 4);
  CHECK(nlohmann::json::parse(lines[0])["fingerprint"] == "job-A");
  CHECK(nlohmann::json::parse(lines[1])["payload"] == payload);
}

TEST_CASE("a truncated or damaged last line is discarded and cut off", "[calibrate][journal]") {
  TempJournalPath path;
  WriteRecords(path.str(), 3);
  const std::string intact = ReadFile(path.str());
  const std::size_t third_line_end = intact.size();
  const std::size_t second_line_end = intact.rfind('\n', third_line_end - 2) + 1;

  SECTION("cut in the middle of the last record") {
    WriteFile(path.str(), intact.substr(0, third_line_end - 10));
  }
  SECTION("the last record complete but for its newline") {
    WriteFile(path.str(), intact.substr(0, third_line_end - 1));
  }
  SECTION("garbage after the last good line") {
    WriteFile(path.str(), intact.substr(0, second_line_end) + "{\"index\":2,\"x\":[1,\n");
  }
  SECTION("zeros after the last good line (file extended, data lost)") {
    WriteFile(path.str(), intact.substr(0, second_line_end) + std::string(40, '\0'));
  }

  const JournalContents contents = ReadJournal(path.str());
  CHECK(contents.records.size() == 2);
  CHECK(contents.discarded_lines == 1);
  {
    Journal journal = Journal::Open(path.str(), "job");
    CHECK(journal.records().size() == 2);
    CHECK(journal.discarded_lines() == 1);
    // The damaged line is gone, so this append starts a clean line.
    CHECK(ReadFile(path.str()) == intact.substr(0, second_line_end));
    journal.Append({2.0, 2.0 / 3.0}, EvaluationOutcome{0.2, "ok", {}}, 0.5);
  }
  const Journal reopened = Journal::Open(path.str(), "job");
  CHECK(reopened.records().size() == 3);
  CHECK(reopened.discarded_lines() == 0);
}

TEST_CASE("a torn header starts the journal afresh", "[calibrate][journal]") {
  TempJournalPath path;
  WriteRecords(path.str(), 0);
  const std::string header = ReadFile(path.str());
  WriteFile(path.str(), header.substr(0, 15));
  const Journal journal = Journal::Open(path.str(), "job");
  CHECK(journal.discarded_lines() == 1);
  CHECK(journal.records().empty());
  CHECK(ReadFile(path.str()) == header);
}

TEST_CASE("corruption before the last line is rejected naming file and line",
          "[calibrate][journal]") {
  TempJournalPath path;
  WriteRecords(path.str(), 4);
  std::vector<std::string> lines = Lines(ReadFile(path.str()));
  REQUIRE(lines.size() == 5);
  std::string expected;
  SECTION("a damaged record") {
    lines[2] = lines[2].substr(0, 20);
    expected = "journal '" + path.str() + "' line 3: not a JSON object";
  }
  SECTION("a lost record") {
    lines.erase(lines.begin() + 2);
    expected = "journal '" + path.str() + "' line 3: index 2, expected 1";
  }
  SECTION("an edited bit pattern") {
    const std::size_t at = lines[3].find("\"x_bits\":[\"") + 11;
    lines[3][at] = 'X';
    expected = "journal '" + path.str() +
               "' line 4: checksum mismatch: the line was changed after it was written";
  }
  SECTION("an edited digit that still parses") {
    // Before the checksum this line was replayed as if the calibration had written it.
    const std::size_t at = lines[2].find("\"wall_time_s\":0.5");
    REQUIRE(at != std::string::npos);
    lines[2][at + 15] = '7';
    expected = "journal '" + path.str() +
               "' line 3: checksum mismatch: the line was changed after it was written";
  }
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  WriteFile(path.str(), text);
  CHECK_THROWS_AS(Journal::Open(path.str(), "job"), JournalError);
  CHECK_THROWS_WITH(Journal::Open(path.str(), "job"), Catch::StartsWith(expected));
  CHECK_THROWS_WITH(ReadJournal(path.str()), Catch::StartsWith(expected));
  // Nothing was cut off: the file is left for a person to inspect.
  CHECK(ReadFile(path.str()) == text);
}

TEST_CASE("a journal of another job is rejected naming both fingerprints", "[calibrate][journal]") {
  TempJournalPath path;
  Journal::Open(path.str(), "paper_matrix.json@3f2a");
  CHECK_THROWS_AS(Journal::Open(path.str(), "table2.json@9c1d"), JournalError);
  CHECK_THROWS_WITH(Journal::Open(path.str(), "table2.json@9c1d"),
                    "journal '" + path.str() +
                        "' was written for job fingerprint 'paper_matrix.json@3f2a', but this "
                        "job's fingerprint is 'table2.json@9c1d': use a new journal or the job "
                        "that wrote it");
}

TEST_CASE("a file that is not a journal is rejected and left alone", "[calibrate][journal]") {
  TempJournalPath path;
  SECTION("one line without a newline (could look like a torn header)") {
    WriteFile(path.str(), "{\"results\": [1, 2, 3]}");
  }
  SECTION("several lines") { WriteFile(path.str(), "a,b\n1,2\n3,4\n"); }
  const std::string text = ReadFile(path.str());
  CHECK_THROWS_WITH(Journal::Open(path.str(), "job"),
                    Catch::Contains("line 1: ") && Catch::Contains("is this a triaxcal journal?"));
  CHECK(ReadFile(path.str()) == text);
}

TEST_CASE("a journal cannot be opened twice at once", "[calibrate][journal]") {
  TempJournalPath path;
  const Journal journal = Journal::Open(path.str(), "job");
  // flock() locks conflict between open files even within one process, as between processes.
  CHECK_THROWS_WITH(Journal::Open(path.str(), "job"),
                    "journal '" + path.str() + "' is in use by another process");
}

TEST_CASE("JournaledObjective computes new points once and replays known ones",
          "[calibrate][journal]") {
  TempJournalPath path;
  Journal journal = Journal::Open(path.str(), "job");
  int calls = 0;
  JournaledObjective objective(
      [&calls](const std::vector<double>& x) {
        ++calls;
        if (x[0] < 0) throw std::runtime_error("simulation crashed");
        std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a measurable evaluation
        return RosenbrockOutcome(x);
      },
      &journal);
  CHECK(objective.Evaluate({0.5, 0.5}) == Rosenbrock({0.5, 0.5}));
  CHECK(objective.Evaluate({0.5, 0.5}) == Rosenbrock({0.5, 0.5}));
  CHECK(calls == 1);
  CHECK(objective.computed_evaluations() == 1);
  CHECK(objective.replayed_evaluations() == 1);
  REQUIRE(journal.records().size() == 1);
  CHECK(journal.records()[0].payload["valley"] == 0.25);
  // The evaluation's own time is journaled: at least the 20 ms it slept (a steady clock).
  CHECK(journal.records()[0].wall_time_s >= 0.02);
  // A crash is not an evaluation: nothing journaled, and the next call tries again.
  CHECK_THROWS_WITH(objective.Evaluate({-1.0, 0.0}), "simulation crashed");
  CHECK_THROWS_WITH(objective.Evaluate({-1.0, 0.0}), "simulation crashed");
  CHECK(calls == 3);
  CHECK(journal.records().size() == 1);
}

TEST_CASE("resume after a kill gives the same answer as an uninterrupted run",
          "[calibrate][journal]") {
  // The answer must be bit-identical, not merely close: replay feeds the optimiser the very values
  // it saw before, so any difference means the replay diverged.
  TempJournalPath reference_path;
  const OptimizerOptions options = ResumeOptions();
  Journal reference_journal = Journal::Open(reference_path.str(), "job");
  JournaledObjective reference_objective(RosenbrockOutcome, &reference_journal);
  const OptimizerSummary reference =
      Minimize(reference_objective.AsObjective(), kStart, kLower, kUpper, options);
  const int unique_points = reference_objective.computed_evaluations();
  REQUIRE(reference.best_value < 1e-12);  // It did converge, so the comparison means something.
  REQUIRE(unique_points == static_cast<int>(reference_journal.records().size()));

  // Killed inside the global phase, inside the local phase, and after the last evaluation.
  for (int kill_after : {40, 170, unique_points}) {
    CAPTURE(kill_after);
    TempJournalPath path;
    {
      Journal journal = Journal::Open(path.str(), "job");
      int calls = 0;
      JournaledObjective dying(
          [&](const std::vector<double>& x) {
            if (calls++ == kill_after) throw SimulatedKill{};
            return RosenbrockOutcome(x);
          },
          &journal);
      if (kill_after < unique_points) {
        CHECK_THROWS_AS(Minimize(dying.AsObjective(), kStart, kLower, kUpper, options),
                        SimulatedKill);
      } else {
        Minimize(dying.AsObjective(), kStart, kLower, kUpper, options);
      }
      CHECK(dying.computed_evaluations() == kill_after);
    }
    Journal journal = Journal::Open(path.str(), "job");
    REQUIRE(static_cast<int>(journal.records().size()) == kill_after);
    int real_calls = 0;
    JournaledObjective resumed(
        [&real_calls](const std::vector<double>& x) {
          ++real_calls;
          return RosenbrockOutcome(x);
        },
        &journal);
    const OptimizerSummary summary =
        Minimize(resumed.AsObjective(), kStart, kLower, kUpper, options);
    CHECK(summary.best_x == reference.best_x);
    CHECK(Bits(summary.best_value) == Bits(reference.best_value));
    CHECK(summary.evaluations == reference.evaluations);
    CHECK(summary.message == reference.message);
    // Only what the killed run had not finished was computed again.
    CHECK(real_calls == unique_points - kill_after);
    CHECK(static_cast<int>(journal.records().size()) == unique_points);
  }
}

TEST_CASE("resume after a real SIGKILL gives the same answer", "[calibrate][journal]") {
  const OptimizerOptions options = ResumeOptions();
  const OptimizerSummary reference =
      Minimize([](const std::vector<double>& x) { return RosenbrockOutcome(x).value; }, kStart,
               kLower, kUpper, options);
  constexpr int kKillAfter = 100;
  TempJournalPath path;

  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // The child never returns into Catch: it dies by SIGKILL, or exits with a code the parent
    // reports as a failure.
    try {
      Journal journal = Journal::Open(path.str(), "job");
      int calls = 0;
      JournaledObjective dying(
          [&calls](const std::vector<double>& x) {
            if (calls++ == kKillAfter) ::raise(SIGKILL);
            return RosenbrockOutcome(x);
          },
          &journal);
      Minimize(dying.AsObjective(), kStart, kLower, kUpper, options);
      ::_exit(3);  // Finished without being killed: kKillAfter is too large.
    } catch (...) {
      ::_exit(4);
    }
  }
  int wait_status = 0;
  REQUIRE(::waitpid(child, &wait_status, 0) == child);
  INFO("child exit code " << (WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : -1));
  REQUIRE(WIFSIGNALED(wait_status));
  REQUIRE(WTERMSIG(wait_status) == SIGKILL);

  Journal journal = Journal::Open(path.str(), "job");
  CHECK(journal.records().size() == kKillAfter);
  CHECK(journal.discarded_lines() == 0);  // The kill came between appends.
  int real_calls = 0;
  JournaledObjective resumed(
      [&real_calls](const std::vector<double>& x) {
        ++real_calls;
        return RosenbrockOutcome(x);
      },
      &journal);
  const OptimizerSummary summary = Minimize(resumed.AsObjective(), kStart, kLower, kUpper, options);
  CHECK(summary.best_x == reference.best_x);
  CHECK(Bits(summary.best_value) == Bits(reference.best_value));
  CHECK(resumed.replayed_evaluations() >= kKillAfter);
  CHECK(real_calls == static_cast<int>(journal.records().size()) - kKillAfter);
}

TEST_CASE("journal lines carry a checksum, and lines written without one are still read",
          "[calibrate][journal]") {
  TempJournalPath path;
  WriteRecords(path.str(), 2);
  std::vector<std::string> lines = Lines(ReadFile(path.str()));
  REQUIRE(lines.size() == 3);
  for (std::size_t i = 1; i < lines.size(); ++i) {
    INFO(lines[i]);
    CHECK(std::regex_search(lines[i], std::regex(",\"checksum\":\"[0-9a-f]{16}\"\\}$")));
  }
  // An older journal's lines: the same without the checksum.
  std::string text = lines[0] + "\n";
  for (std::size_t i = 1; i < lines.size(); ++i) {
    text += lines[i].substr(0, lines[i].rfind(",\"checksum\"")) + "}\n";
  }
  WriteFile(path.str(), text);
  const JournalContents contents = ReadJournal(path.str());
  CHECK(contents.records.size() == 2);
  CHECK(contents.discarded_lines == 0);
  CHECK(contents.records[1].value == 0.1);
}

TEST_CASE("a journal that is a symbolic link is neither read nor appended to",
          "[calibrate][journal]") {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("triaxcal_journal_link_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::filesystem::path elsewhere = dir / "elsewhere.jsonl";
  { Journal::Open(elsewhere.string(), "fp"); }
  const std::filesystem::path link = dir / "journal.jsonl";
  std::filesystem::create_symlink(elsewhere, link);
  const auto size = std::filesystem::file_size(elsewhere);
  // Before: opened through the link, appending to elsewhere.jsonl.
  CHECK_THROWS_AS(Journal::Open(link.string(), "fp"), JournalError);
  CHECK_THROWS_WITH(ReadJournal(link.string()),
                    Catch::Contains("is a symbolic link; a journal is never read or written "
                                    "through one"));
  CHECK(std::filesystem::file_size(elsewhere) == size);
  std::filesystem::remove_all(dir);
}

}  // namespace triaxcal::calibrate
