// Tests of calibrate/calibration through the same journaling, objective, optimiser and output
// path as a real calibration, with a cheap fake simulator in place of the DEM (the real one is
// exercised by calibrate_command_test.cpp): a twin is recovered and the parameters the data cannot
// see are flagged; a killed job (exception, SIGKILL, Ctrl-C) resumes to the same answer bit for
// bit; failed simulations are journaled and penalised without ending the job.
#include "calibrate/fit/calibration.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "calibrate/fit/calibration_outputs.h"
#include "calibrate/fit/dem_simulator.h"
#include "calibrate/fit/packing_average.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;

class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    static std::atomic<int> counter{0};
    path_ = fs::temp_directory_path() / ("triaxcal_calibration_test_" + std::to_string(::getpid()) +
                                         "_" + name + "_" + std::to_string(counter++));
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string str() const { return path_.string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::uint64_t Bits(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

// The twin of these tests: two drained conditions; friction, kn, kn/ks and the bond strength
// free. The fake below ignores kn/ks (volumetric weight 0 hides it anyway) and never breaks a
// bond, so those two must be flagged.
json FakeTwinJob() {
  return json::parse(R"({
    "simulation": {"sample": {"diameter_mm": 12, "height_mm": 24, "generation_friction": 0.3},
                   "test": {"axial_strain_end_pct": 5, "measurement_radius_mm": 5}},
    "densities": [{"name": "loose", "porosity": 0.42}],
    "conditions": [{"confining_kPa": 100, "drainage": "drained"},
                   {"confining_kPa": 300, "drainage": "drained"}],
    "synthetic_reference": {"seed": 7, "parameters": {"friction": 0.5, "kn_N_per_m": 6e4,
                                                      "bond_tensile_N": 5000}},
    "parameters": {"friction": {"initial": 0.3, "lower": 0.1, "upper": 1.0},
                   "kn_N_per_m": {"initial": 2e4, "lower": 1e4, "upper": 1e6, "log": true},
                   "kn_over_ks": {"initial": 2.0, "lower": 1.0, "upper": 4.0},
                   "bond_tensile_N": {"initial": 100, "lower": 1, "upper": 1e4, "log": true}},
    "optimizer": {"max_evaluations": 200}
  })");
}

// The same with the bond strength fixed, for the tests that count the fake's calls as journal
// records: with it free, a Jacobian's stronger-bond point repeats its centre's runs
// (UnbrokenBondRuns) and is journaled without a call.
json FakeTwinJobBondFixed() {
  json document = FakeTwinJob();
  document["parameters"]["bond_tensile_N"] = 100;
  return document;
}

// A deterministic stand-in for the DEM: a hyperbolic-tangent deviator curve whose initial slope
// comes from kn (E = kn / 2 mm) and whose strength from friction and porosity,
//   q(eps) = s q_ult tanh(E eps / q_ult),  q_ult = sigma (1 + 3 mu) (1 + 2 (0.42 - n)),
// with a seed-dependent factor s = 1 + 0.01 (seed mod 5 - 2) standing for sample-to-sample
// scatter. Above friction `fail_above` it reports an unstable run.
struct FakeDem {
  int calls = 0;        // calls, the reference's not counted
  int throw_at = -1;    // throw on this call (a kill); -1 never
  int sigkill_at = -1;  // raise SIGKILL on this call
  int stop_at = -1;     // raise *stop and return stopped runs on this call
  std::atomic<bool>* stop = nullptr;
  double fail_above = 10.0;
  // > 0: the porosity a run sees is its target rounded to this grid, as a packing held to a
  // tolerance settles to the same porosity for targets a fraction of the tolerance apart.
  double porosity_grid = 0.0;
};

struct SimulatedKill {};

ConditionSimulator MakeFake(const CalibrationJob& job, FakeDem* fake) {
  return [&job, fake](const std::vector<double>& v, double /*shear ratio*/, std::uint64_t seed) {
    if (seed != job.synthetic.seed) {
      const int call = fake->calls++;
      if (call == fake->throw_at) throw SimulatedKill{};
      if (call == fake->sigkill_at) ::raise(SIGKILL);
      if (call == fake->stop_at) fake->stop->store(true);
    }
    const bool stopped = fake->stop != nullptr && fake->stop->load();
    std::vector<SimulatedCondition> out(job.conditions.size());
    for (std::size_t c = 0; c < job.conditions.size(); ++c) {
      kernel::TriaxialResult& r = out[c].result;
      if (stopped) {
        r.status = kernel::TriaxialStatus::kStopped;
        r.message = "stopped";
        continue;
      }
      if (v[0] > fake->fail_above) {
        r.status = kernel::TriaxialStatus::kUnstable;
        r.message = "fake: unstable above friction " + FormatValue(fake->fail_above);
        // As a shear check that refused the step records it: above its accepted limit.
        r.time_step = 3e-6;
        r.time_step_limit = 2.5e-6;
        r.time_step_over_limit = 1.2;
        continue;
      }
      const double sigma = job.conditions[c].confining_stress;
      double porosity = v[job.densities[job.conditions[c].density].porosity_parameter];
      if (fake->porosity_grid > 0.0) {
        porosity = fake->porosity_grid * std::round(porosity / fake->porosity_grid);
      }
      const double e_modulus = v[1] / 2e-3;
      const double q_ult = sigma * (1.0 + 3.0 * v[0]) * (1.0 + 2.0 * (0.42 - porosity));
      const double s = 1.0 + 0.01 * (static_cast<double>(seed % 5) - 2.0);
      const int rows = static_cast<int>(std::lround(job.conditions[c].axial_strain_end / 1e-3));
      for (int i = 0; i <= rows; ++i) {
        kernel::CurvePoint p;
        p.step = i;
        p.axial_strain = 1e-3 * i;
        p.deviator = s * q_ult * std::tanh(e_modulus * p.axial_strain / q_ult);
        p.radial_stress = sigma;
        p.axial_stress = sigma + p.deviator;
        p.mean_effective = sigma + p.deviator / 3.0;
        p.volumetric_strain = 0.2 * p.axial_strain;
        r.curve.push_back(p);
      }
      r.status = kernel::TriaxialStatus::kCompleted;
      r.message = "completed";
      r.particles = 250;
      r.time_step = 1e-6;
      r.time_step_limit = 2.5e-6;
      r.time_step_over_limit = 0.4;
      r.bonds_installed = v[3] > 0.0 ? 500 : 0;
      out[c].bonds.bonds_installed = r.bonds_installed;
      out[c].bonds.max_bond_tension_N = 0.3;
      out[c].bonds.max_bond_shear_N = 0.4;
      out[c].bonds.max_normal_force_N = 2.0;
      out[c].bonds.max_shear_force_N = 0.6;
    }
    return out;
  };
}

CalibrationResult Calibrate(const CalibrationJob& job, FakeDem* fake, const std::string& out,
                            const std::atomic<bool>* stop = nullptr,
                            std::vector<std::string>* log = nullptr) {
  CalibrationOptions options;
  options.out_dir = out;
  options.stop_requested = stop;
  if (log != nullptr) options.log = [log](const std::string& line) { log->push_back(line); };
  return RunCalibration(job, MakeFake(job, fake), options);
}

const ParameterIdentifiability& Find(const CalibrationResult& result, const std::string& name) {
  for (const ParameterIdentifiability& p : result.identifiability->parameters) {
    if (p.name == name) return p;
  }
  FAIL("no parameter " << name);
  return result.identifiability->parameters.front();
}

bool HasFlag(const ParameterIdentifiability& p, const std::string& flag) {
  for (const std::string& f : p.flags) {
    if (f == flag) return true;
  }
  return false;
}

// What must be equal between an uninterrupted and a resumed calibration.
void CheckSameAnswer(const CalibrationResult& a, const CalibrationResult& b) {
  REQUIRE(a.best_point.size() == b.best_point.size());
  for (std::size_t j = 0; j < a.best_point.size(); ++j) {
    CHECK(Bits(a.best_point[j]) == Bits(b.best_point[j]));
  }
  CHECK(Bits(a.best_objective) == Bits(b.best_objective));
  CHECK(a.best_record == b.best_record);
  CHECK(a.records.size() == b.records.size());
  CHECK(a.optimizer.message == b.optimizer.message);
  REQUIRE(a.identifiability.has_value());
  REQUIRE(b.identifiability.has_value());
  for (std::size_t j = 0; j < a.identifiability->parameters.size(); ++j) {
    const ParameterIdentifiability& x = a.identifiability->parameters[j];
    const ParameterIdentifiability& y = b.identifiability->parameters[j];
    CHECK(x.flags == y.flags);
    CHECK(x.standard_error.has_value() == y.standard_error.has_value());
    if (x.standard_error && y.standard_error)
      CHECK(Bits(*x.standard_error) == Bits(*y.standard_error));
  }
}

// Runs `job` in a fresh folder until the fake throws on call `kill_at` (a kill), then resumes
// it there; the resumed fake's call count goes to *resumed_calls.
CalibrationResult KillAndResume(const CalibrationJob& job, int kill_at, const std::string& name,
                                int* resumed_calls) {
  TempDir out(name);
  FakeDem dying;
  dying.throw_at = kill_at;
  CHECK_THROWS_AS(Calibrate(job, &dying, out.str()), SimulatedKill);
  FakeDem resumed_fake;
  CalibrationResult resumed = Calibrate(job, &resumed_fake, out.str());
  *resumed_calls = resumed_fake.calls;
  return resumed;
}

TEST_CASE("a fake twin is recovered and the parameters the data cannot see are flagged",
          "[calibrate][calibration]") {
  const CalibrationJob job = ParseCalibrationJob(FakeTwinJob(), kSourceDir);
  TempDir out("recover");
  FakeDem fake;
  const CalibrationResult result = Calibrate(job, &fake, out.str());
  // The fake's scatter (calibration seed 1: s = 0.99; reference seed 7: s = 1) shifts the exact
  // answer to mu = (2.5 / 0.99 - 1) / 3 = 0.508 and kn to 6e4 / 0.99 = 60600 N/m; 2 % covers that
  // and the optimiser's tolerance.
  CHECK(result.best_values[0] == Approx(0.5).epsilon(0.02));
  CHECK(result.best_values[1] == Approx(6e4).epsilon(0.02));
  REQUIRE(result.identifiability.has_value());
  const ParameterIdentifiability& mu = Find(result, "friction");
  const ParameterIdentifiability& kn = Find(result, "kn_N_per_m");
  const ParameterIdentifiability& ratio = Find(result, "kn_over_ks");
  const ParameterIdentifiability& bond = Find(result, "bond_tensile_N");
  CHECK(mu.identifiable);
  CHECK(kn.identifiable);
  CHECK(mu.standard_error.has_value());
  CHECK(HasFlag(ratio, "insensitive"));
  CHECK(HasFlag(bond, "insensitive"));
  REQUIRE(HasFlag(bond, "bond_never_breaks"));
  CHECK(bond.reasons.back().find("no bond broke in any condition (1000 bonds installed") == 0);
  // The reference was written as lab-format files labelled synthetic, and read back.
  CHECK(result.reference_tests[0].data_set == "synthetic");
  CHECK(result.reference_tests[0].test_id == "SYNTHETIC-drained_100kPa");
  CHECK(fs::exists(out.path() / "reference" / "drained_300kPa" / "reference.csv"));
  // The journal holds every evaluation, with the phase and per-condition metrics.
  const JournalContents journal = ReadJournal((out.path() / kJournalFile).string());
  CHECK(journal.records.size() == result.records.size());
  CHECK(journal.records.front().payload["phase"] == "optimisation");
  const std::size_t last = journal.records.size() - 1;
  CHECK(journal.records[last - 3].payload["phase"] == "identifiability");
  CHECK(journal.records[last - 1].payload["phase"] == "scatter");
  CHECK(journal.records[last - 1].payload["packing_seed"] == 3);
  // Last, the truth with the calibration's packing. The fake's truth curves are 0.99 times the
  // reference's, which the fit makes up with more friction and kn: the fit scores better, and
  // the note puts its error down to the sample scatter.
  CHECK(journal.records[last].payload["phase"] == "truth");
  CHECK(journal.records[last].payload["packing_seed"] == 1);
  CHECK(journal.records[last].payload["parameters"]["friction"] == 0.5);
  REQUIRE(result.truth_objective.has_value());
  CHECK(result.truth_record == static_cast<int>(last));
  CHECK(*result.truth_objective > result.best_objective);
  CHECK(*result.truth_objective > 0.0);
  bool scatter_note = false;
  for (const std::string& note : result.notes) {
    scatter_note |= note.find("the true parameters score ") == 0 &&
                    note.find("is the sample scatter") != std::string::npos;
  }
  CHECK(scatter_note);
  // Scatter seeds 2 and 3 scale the fake's curves by 1.00 and 1.01 against the calibration's
  // 0.99: the fit would move by about 1-2 % in friction and kn.
  REQUIRE(mu.scatter_standard_error.has_value());
  CHECK(*mu.relative_scatter_standard_error > 0.005);
  CHECK(*mu.relative_scatter_standard_error < 0.05);
  CHECK(journal.records.front().payload["conditions"][1]["name"] == "drained_300kPa");

  WriteCalibrationOutputs(job, result, out.str(), /*complete=*/true);
  const std::string history = ReadText(out.path() / "history.csv");
  CHECK(history.rfind("evaluation,objective,best_objective,friction,kn_N_per_m,kn_over_ks,"
                      "bond_tensile_N,phase,status\n",
                      0) == 0);
  CHECK(ReadText(out.path() / "conditions.csv")
            .rfind("condition,lab_metadata,confining_kPa,drainage,density,porosity,reference,"
                   "axial_strain_end_pct\ndrained_100kPa,reference/drained_100kPa/reference.json,"
                   "100,drained,loose,0.42,synthetic,5\n",
                   0) == 0);
  for (const char* file :
       {"fit_table.csv", "calibration.json", "identifiability.json", "sensitivity.csv",
        "correlation.csv", "evaluations.csv", "fit/drained_100kPa/curve.csv",
        "fit/drained_300kPa/comparison.csv", "fit/drained_300kPa/summary.json"}) {
    CHECK(fs::exists(out.path() / file));
  }
  const json summary = json::parse(ReadText(out.path() / "calibration.json"));
  CHECK(summary["reference"] == "synthetic");
  CHECK(summary["parameters"]["friction"]["synthetic_true_value"] == 0.5);
  CHECK(std::fabs(summary["parameters"]["friction"]["recovery_error_pct"].get<double>()) < 2.0);
  CHECK(summary["synthetic_truth"]["evaluation"] == result.truth_record);
  CHECK(summary["synthetic_truth"]["fit_is_better"] == true);
  CHECK(summary["parameters"]["friction"]["truth_distance_standard_errors"].is_number());
  CHECK(summary["evaluations"]["truth"] == 1);
  CHECK(summary["evaluations"]["identifiability"] == 2 * 4 + 2);
}

TEST_CASE("a porosity held to a tolerance is differenced with a step of several tolerances",
          "[calibrate][calibration]") {
  // The twin's porosity free in [0.38, 0.44] against a truth of 0.42, the fake seeing each
  // porosity on a grid of the tolerance 0.003: 2 % of the box (0.0012) differences nothing from
  // the start 0.401, so without the porosity step the search never moves the porosity; with it
  // (3 tolerances, 0.009) the fit lands in the answer's grid cell and the identifiability
  // analysis differences the porosity by +-0.009.
  json document = FakeTwinJobBondFixed();
  document["simulation"]["sample"]["porosity_tolerance"] = 0.003;
  document["densities"][0]["porosity"] = {{"initial", 0.401}, {"lower", 0.38}, {"upper", 0.44}};
  // The fake's strength is (1 + 3 friction)(1 + 2 (0.42 - n)): friction stays fixed at the
  // truth, or it would trade off exactly against the porosity.
  document["parameters"]["friction"] = 0.5;
  document["parameters"]["kn_over_ks"] = 1.33;
  document["optimizer"] = {{"local_algorithm", "levenberg-marquardt"}, {"max_evaluations", 60}};
  document["identifiability"] = {{"scatter_seeds", json::array()},
                                 {"better_neighbour_continuations", 0}};
  document["synthetic_reference"]["score_truth"] = false;
  document["synthetic_reference"]["porosity"] = {{"loose", 0.42}};
  const std::size_t porosity = 1;  // kn, porosity_loose
  json off_document = document;
  off_document["optimizer"]["porosity_step_tolerances"] = 0;
  const CalibrationJob off = ParseCalibrationJob(off_document, kSourceDir);
  TempDir off_out("porosity_step_off");
  FakeDem off_fake;
  off_fake.porosity_grid = 0.003;
  const CalibrationResult stuck = Calibrate(off, &off_fake, off_out.str());
  CHECK(stuck.best_point.size() == 2);
  CHECK(stuck.best_values[off.parameters.free()[porosity]] == 0.401);

  const CalibrationJob job = ParseCalibrationJob(document, kSourceDir);
  TempDir out("porosity_step_on");
  FakeDem fake;
  fake.porosity_grid = 0.003;
  std::vector<std::string> log;
  const CalibrationResult result = Calibrate(job, &fake, out.str(), nullptr, &log);
  const double fitted = result.best_values[job.parameters.free()[porosity]];
  // The fake's scatter (calibration seed 0.99 of the reference's curves) moves the exact answer
  // to n = 0.42 - (1 / 0.99 - 1) / 2 = 0.41495, whose nearest grid point is 0.414.
  CHECK(std::fabs(fitted - 0.414) <= 0.0015 + 1e-12);
  CHECK(result.best_objective < stuck.best_objective);
  const JournalContents journal = ReadJournal((out.path() / kJournalFile).string());
  std::vector<double> differenced;
  for (const JournalRecord& record : journal.records) {
    if (record.payload["phase"] != "identifiability") continue;
    const double moved = record.payload["parameters"]["porosity_loose"].get<double>();
    if (moved != fitted) differenced.push_back(moved - fitted);
  }
  REQUIRE(differenced.size() == 2);
  CHECK(std::fabs(differenced[0]) == Approx(0.009).epsilon(1e-9));
  CHECK(differenced[0] == Approx(-differenced[1]).epsilon(1e-9));
  bool logged = false;
  for (const std::string& line : log)
    logged |= line.find("porosity_loose +-0.009") != std::string::npos;
  CHECK(logged);
}

TEST_CASE("a twin's truth that the job cannot represent is not scored, and says why",
          "[calibrate][calibration]") {
  json document = FakeTwinJob();
  document["parameters"]["friction"]["upper"] = 0.45;  // the truth is 0.5
  const CalibrationJob outside = ParseCalibrationJob(document, kSourceDir);
  TempDir out("truth_outside");
  FakeDem fake;
  const CalibrationResult result = Calibrate(outside, &fake, out.str());
  CHECK_FALSE(result.truth_objective.has_value());
  CHECK(result.truth_record == -1);
  bool said = false;
  for (const std::string& note : result.notes) {
    said |= note == "truth not scored: the true friction 0.5 lies outside the bounds [0.1, 0.45]";
  }
  CHECK(said);
  // score_truth: false skips it without a note.
  document = FakeTwinJob();
  document["synthetic_reference"]["score_truth"] = false;
  TempDir off("truth_off");
  FakeDem off_fake;
  const CalibrationResult not_scored =
      Calibrate(ParseCalibrationJob(document, kSourceDir), &off_fake, off.str());
  CHECK(not_scored.truth_record == -1);
  for (const JournalRecord& r : not_scored.records) CHECK(r.payload["phase"] != "truth");
}

TEST_CASE("Levenberg-Marquardt recovers the fake twin in fewer evaluations than BOBYQA",
          "[calibrate][calibration]") {
  json document = FakeTwinJob();
  document["optimizer"] = {{"local_algorithm", "levenberg-marquardt"}, {"max_evaluations", 200}};
  const CalibrationJob job = ParseCalibrationJob(document, kSourceDir);
  TempDir out("recover_lm");
  FakeDem fake;
  const CalibrationResult result = Calibrate(job, &fake, out.str());
  CAPTURE(result.optimizer.message);
  // The same answer as BOBYQA's (2 %: see the test above).
  CHECK(result.best_values[0] == Approx(0.5).epsilon(0.02));
  CHECK(result.best_values[1] == Approx(6e4).epsilon(0.02));
  CHECK(result.optimizer.status == OptimizerStatus::kConverged);
  TempDir bobyqa_out("recover_bobyqa");
  FakeDem bobyqa_fake;
  const CalibrationResult bobyqa =
      Calibrate(ParseCalibrationJob(FakeTwinJob(), kSourceDir), &bobyqa_fake, bobyqa_out.str());
  CAPTURE(bobyqa.optimizer.message);
  CHECK(result.optimizer.evaluations < bobyqa.optimizer.evaluations);
  // The parameters the fake ignores (kn/ks, the bond) are flagged as with BOBYQA.
  REQUIRE(result.identifiability.has_value());
  CHECK(HasFlag(Find(result, "kn_over_ks"), "insensitive"));
  CHECK(HasFlag(Find(result, "bond_tensile_N"), "bond_never_breaks"));
}

TEST_CASE("a calibration killed at any point resumes to the same answer",
          "[calibrate][calibration]") {
  // Both kinds of local search: BOBYQA replays values, Levenberg-Marquardt also the residuals,
  // which a resumed run reads back from the journal's JSON (they must round-trip bit for bit).
  json document = FakeTwinJobBondFixed();
  const char* algorithm = GENERATE("bobyqa", "levenberg-marquardt");
  CAPTURE(algorithm);
  document["optimizer"]["local_algorithm"] = algorithm;
  const CalibrationJob job = ParseCalibrationJob(document, kSourceDir);
  TempDir reference_dir("reference");
  FakeDem reference_fake;
  const CalibrationResult reference = Calibrate(job, &reference_fake, reference_dir.str());
  const int total = reference_fake.calls;
  REQUIRE(total == static_cast<int>(reference.records.size()));
  REQUIRE(total > 20);
  // Killed early, in the middle of the search, and during the identifiability differences.
  for (int kill_at : {3, total / 2, total - 2}) {
    CAPTURE(kill_at);
    int resumed_calls = 0;
    const CalibrationResult resumed = KillAndResume(job, kill_at, "kill", &resumed_calls);
    CheckSameAnswer(reference, resumed);
    // Only what the killed job had not finished was simulated again.
    CHECK(resumed_calls == total - kill_at);
    CHECK(resumed.computed_evaluations == total - kill_at);
  }
}

TEST_CASE("a calibration killed by SIGKILL resumes to the same answer",
          "[calibrate][calibration]") {
  const CalibrationJob job = ParseCalibrationJob(FakeTwinJobBondFixed(), kSourceDir);
  TempDir reference_dir("sigkill_reference");
  FakeDem reference_fake;
  const CalibrationResult reference = Calibrate(job, &reference_fake, reference_dir.str());
  constexpr int kKillAt = 17;
  TempDir out("sigkill");
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    try {
      FakeDem dying;
      dying.sigkill_at = kKillAt;
      Calibrate(job, &dying, out.str());
      ::_exit(3);  // not killed: kKillAt too large
    } catch (...) {
      ::_exit(4);
    }
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  REQUIRE(WIFSIGNALED(status));
  REQUIRE(WTERMSIG(status) == SIGKILL);
  CHECK(ReadJournal((out.path() / kJournalFile).string()).records.size() == kKillAt);
  FakeDem resumed_fake;
  const CalibrationResult resumed = Calibrate(job, &resumed_fake, out.str());
  CheckSameAnswer(reference, resumed);
  CHECK(resumed_fake.calls == reference_fake.calls - kKillAt);
}

TEST_CASE("a stop request abandons the running evaluation unjournaled, resume completes it",
          "[calibrate][calibration]") {
  const CalibrationJob job = ParseCalibrationJob(FakeTwinJobBondFixed(), kSourceDir);
  TempDir reference_dir("stop_reference");
  FakeDem reference_fake;
  const CalibrationResult reference = Calibrate(job, &reference_fake, reference_dir.str());
  TempDir out("stop");
  std::atomic<bool> stop{false};
  FakeDem stopping;
  stopping.stop = &stop;
  stopping.stop_at = 9;
  CHECK_THROWS_AS(Calibrate(job, &stopping, out.str(), &stop), CalibrationInterrupted);
  // The stopped evaluation is not a failure: it is not in the journal.
  CHECK(ReadJournal((out.path() / kJournalFile).string()).records.size() == 9);
  FakeDem resumed_fake;
  CheckSameAnswer(reference, Calibrate(job, &resumed_fake, out.str()));
}

TEST_CASE("an optimum on a bound is flagged at_bound", "[calibrate][calibration]") {
  // The true friction 0.5 lies above the box [0.1, 0.4]: the search ends on the upper bound.
  json document = FakeTwinJob();
  document["parameters"] = json::parse(R"({"friction": {"initial": 0.3, "lower": 0.1,
                                                        "upper": 0.4},
                                           "kn_N_per_m": {"initial": 6e4, "lower": 1e4,
                                                          "upper": 1e6, "log": true}})");
  const CalibrationJob job = ParseCalibrationJob(document, kSourceDir);
  TempDir out("bound");
  FakeDem fake;
  const CalibrationResult result = Calibrate(job, &fake, out.str());
  CHECK(result.best_values[0] == 0.4);
  const ParameterIdentifiability& mu = Find(result, "friction");
  REQUIRE(HasFlag(mu, "at_bound"));
  CHECK_FALSE(mu.identifiable);
  CHECK(mu.reasons.back().find("the optimum lies on the upper bound 0.4") == 0);
  CHECK_FALSE(HasFlag(Find(result, "kn_N_per_m"), "at_bound"));
}

// A search cut short (a budget of 6 evaluations from friction 0.3, kn 20 kN/m) leaves the
// optimum where a finite-difference point scores lower. Without continuations the report says
// so (not_at_minimum); with them the local phase goes on from that point, and a kill during a
// continuation resumes to the same answer.
TEST_CASE("a finite-difference point below the optimum continues the local search",
          "[calibrate][calibration]") {
  json document = FakeTwinJob();
  document["parameters"] = json::parse(R"({"friction": {"initial": 0.3, "lower": 0.1,
                                                        "upper": 1.0},
                                           "kn_N_per_m": {"initial": 2e4, "lower": 1e4,
                                                          "upper": 1e6, "log": true}})");
  document["optimizer"] = {{"max_evaluations", 6}};
  document["identifiability"] = {{"better_neighbour_continuations", 0}};
  const CalibrationJob stopped_short = ParseCalibrationJob(document, kSourceDir);
  TempDir short_dir("continue_none");
  FakeDem short_fake;
  const CalibrationResult short_result = Calibrate(stopped_short, &short_fake, short_dir.str());
  CAPTURE(short_result.optimizer.message);
  REQUIRE(short_result.identifiability.has_value());
  const bool flagged = HasFlag(Find(short_result, "friction"), "not_at_minimum") ||
                       HasFlag(Find(short_result, "kn_N_per_m"), "not_at_minimum");
  REQUIRE(flagged);

  document["identifiability"] = {{"better_neighbour_continuations", 20}};
  const CalibrationJob job = ParseCalibrationJob(document, kSourceDir);
  TempDir out("continue");
  FakeDem fake;
  std::vector<std::string> log;
  const CalibrationResult result = Calibrate(job, &fake, out.str(), nullptr, &log);
  CAPTURE(result.optimizer.message);
  CHECK(result.optimizer.message.find("; continuation 1 from ") != std::string::npos);
  CHECK(result.best_objective < short_result.best_objective);
  // The continuations walk on to the fake's exact answer (mu 0.508, kn 60,600 N/m; see the first
  // test): closer than the short search got.
  CHECK(std::fabs(result.best_values[0] - 0.508) < std::fabs(short_result.best_values[0] - 0.508));
  CHECK(std::fabs(std::log(result.best_values[1] / 60600.0)) <
        std::fabs(std::log(short_result.best_values[1] / 60600.0)));
  // The progress line after a continuation starts counts the difference point it started from
  // as the best so far. Checked where that line's own objective is worse than the start's (so
  // the best can only be the start's): at least one continuation here has one.
  int checked = 0;
  for (std::size_t at = 0; at + 1 < log.size(); ++at) {
    if (log[at].rfind("continuation ", 0) != 0) continue;
    const std::string& line = log[at + 1];
    CAPTURE(log[at], line);
    const std::size_t start_at = log[at].find(" has objective ");
    const std::size_t value_at = line.find(": objective ");
    const std::size_t best_at = line.find(", best ");
    REQUIRE(start_at != std::string::npos);
    REQUIRE(value_at != std::string::npos);
    REQUIRE(best_at != std::string::npos);
    const double start_value = std::stod(log[at].substr(start_at + 15));
    if (!(std::stod(line.substr(value_at + 12)) > start_value)) continue;
    // 1e-5: both numbers are printed to 6 significant digits.
    CHECK(std::stod(line.substr(best_at + 7)) == Approx(start_value).epsilon(1e-5));
    ++checked;
  }
  CHECK(checked >= 1);
  // The journal: optimisation records after the first finite differences.
  bool optimisation_after_differences = false, differences_seen = false;
  for (const JournalRecord& r : result.records) {
    const std::string phase = r.payload["phase"];
    if (phase == "identifiability") differences_seen = true;
    if (phase == "optimisation" && differences_seen) optimisation_after_differences = true;
  }
  CHECK(optimisation_after_differences);
  // The final report's neighbours: none beats the optimum unless the continuations ran out.
  REQUIRE(result.identifiability.has_value());
  REQUIRE(result.optimizer.phases.size() < 1 + 20);
  CHECK_FALSE(HasFlag(Find(result, "friction"), "not_at_minimum"));
  CHECK_FALSE(HasFlag(Find(result, "kn_N_per_m"), "not_at_minimum"));
  for (const std::string& note : result.notes)
    CHECK(note.find("lower objective") == std::string::npos);
  // Every evaluation was computed once; the best point may be a finite-difference point that
  // the last continuation could not improve on, whose curves are then simulated once more for
  // the report (only the optimisation phase keeps its best curves as it goes).
  CHECK(result.computed_evaluations == static_cast<int>(result.records.size()));
  CHECK(result.replayed_evaluations == 0);
  const bool best_is_difference =
      result.records[result.best_record].payload["phase"] == "identifiability";
  CHECK(fake.calls == static_cast<int>(result.records.size()) + (best_is_difference ? 1 : 0));

  // A reached stop value is "good enough": no continuation then.
  document["optimizer"]["stop_value"] = 0.5;
  TempDir good_enough("continue_stop_value");
  FakeDem good_enough_fake;
  const CalibrationResult stopped_at_value =
      Calibrate(ParseCalibrationJob(document, kSourceDir), &good_enough_fake, good_enough.str());
  CAPTURE(stopped_at_value.optimizer.message);
  CHECK(stopped_at_value.optimizer.status == OptimizerStatus::kStopValueReached);
  CHECK(stopped_at_value.optimizer.message.find("continuation") == std::string::npos);
  document["optimizer"].erase("stop_value");

  // Killed at the second new evaluation of the first continuation (the short search's 6
  // evaluations and its 4 differences come first), resumed: the same answer, nothing computed
  // twice.
  const int kill_at = 6 + 4 + 1;
  REQUIRE(kill_at < fake.calls);
  int resumed_calls = 0;
  const CalibrationResult resumed = KillAndResume(job, kill_at, "continue_kill", &resumed_calls);
  CheckSameAnswer(result, resumed);
  CHECK(resumed_calls == fake.calls - kill_at);
  CHECK(resumed.replayed_evaluations == kill_at);
}

TEST_CASE("failed simulations are journaled with their reason and penalised",
          "[calibrate][calibration]") {
  json document = FakeTwinJob();
  // Start just below the failing region: BOBYQA's first step (0.1 of the box) lands in it. (A
  // start inside it would stall a local method on the flat penalty.)
  document["parameters"] = json::parse(R"({"friction": {"initial": 0.85, "lower": 0.1,
                                                        "upper": 1.0}})");
  const CalibrationJob job = ParseCalibrationJob(document, kSourceDir);
  TempDir out("failures");
  FakeDem fake;
  fake.fail_above = 0.9;
  const CalibrationResult result = Calibrate(job, &fake, out.str());
  int failed = 0;
  for (const JournalRecord& r : result.records) {
    // Every condition's journal entry records the step against its limit, failed or not.
    for (const json& c : r.payload["conditions"]) {
      CHECK(c["time_step_s"].get<double>() == (r.status == "failed" ? 3e-6 : 1e-6));
      CHECK(c["time_step_limit_s"].get<double>() == 2.5e-6);
      CHECK(c["time_step_over_limit"].get<double>() == (r.status == "failed" ? 1.2 : 0.4));
    }
    if (r.status != "failed") continue;
    ++failed;
    CHECK(r.value == job.objective.failure_penalty);
    CHECK(r.payload["failures"][0].get<std::string>().find(
              "drained_100kPa: simulation unstable: fake: unstable above friction 0.9") == 0);
  }
  CHECK(failed >= 1);
  CHECK(result.best_values[0] == Approx(0.508).epsilon(0.02));
  CHECK(result.best_objective < 0.01);
  WriteCalibrationOutputs(job, result, out.str(), true);
  CHECK(ReadText(out.path() / "history.csv").find(",inf,") != std::string::npos);
}

TEST_CASE("the reconsolidation reach measures each law's own parameters",
          "[calibrate][calibration]") {
  // |ln ratio| <= 0.25 on each: kn and ks (Hertz-Mindlin: its coefficients from G and nu),
  // friction and rolling friction.
  kernel::LinearContactParams a;
  kernel::LinearContactParams b = a;
  b.normal_stiffness *= 1.2;
  b.shear_stiffness *= 1.2;
  b.friction *= 0.8;
  CHECK(WithinReconsolidationReach(a, b));
  b.shear_stiffness = a.shear_stiffness * 1.3;
  CHECK_FALSE(WithinReconsolidationReach(a, b));

  kernel::LinearContactParams rolling = a;
  rolling.rolling_friction = 0.2;
  kernel::LinearContactParams near_rolling = rolling;
  near_rolling.rolling_friction = 0.24;
  CHECK(WithinReconsolidationReach(rolling, near_rolling));
  near_rolling.rolling_friction = 0.3;
  CHECK_FALSE(WithinReconsolidationReach(rolling, near_rolling));
  CHECK_FALSE(WithinReconsolidationReach(a, rolling));  // none against some

  kernel::LinearContactParams hertz = a;
  hertz.model = kernel::ContactModelKind::kHertz;
  kernel::LinearContactParams stiffer = hertz;
  stiffer.normal_stiffness *= 10.0;  // not read by Hertz-Mindlin
  CHECK(WithinReconsolidationReach(hertz, stiffer));
  stiffer.shear_modulus = hertz.shear_modulus * 1.5;
  CHECK_FALSE(WithinReconsolidationReach(hertz, stiffer));
  stiffer.shear_modulus = hertz.shear_modulus * 1.2;
  CHECK(WithinReconsolidationReach(hertz, stiffer));
}

TEST_CASE("a preparation's journal record reads back to the same contacts",
          "[calibrate][calibration]") {
  // The job's law has rolling friction 0.2; a candidate at rolling friction 0 (a calibrated
  // lower bound) must not read back as the law's 0.2, nor a Hertz candidate's G as the law's.
  kernel::LinearContactParams law;
  law.rolling_friction = 0.2;
  PackingPreparation p;
  p.packing_seed = 3;
  p.searched = false;
  p.contact = law;
  p.contact.rolling_friction = 0.0;
  p.contact.normal_stiffness = 7e4;
  p.preparation.contact = p.contact;  // its own search: the same contacts
  p.preparation.friction = 0.31;
  p.preparation.porosity = 0.4012;
  const PackingPreparation back = PreparationFromRecord(PreparationRecord(p, law), law);
  CHECK(back.packing_seed == 3);
  CHECK_FALSE(back.searched);
  CHECK(kernel::SamePreparationContacts(back.contact, p.contact));
  CHECK(back.contact.rolling_friction == 0.0);
  CHECK(kernel::SamePreparationContacts(back.preparation.contact, p.preparation.contact));
  CHECK(back.preparation.contact.rolling_friction == 0.0);
  CHECK(back.preparation.friction == 0.31);
  CHECK(back.preparation.porosity == 0.4012);

  kernel::LinearContactParams hertz;
  hertz.model = kernel::ContactModelKind::kHertz;
  PackingPreparation h;
  h.contact = hertz;
  h.contact.shear_modulus = 2.5e8;
  h.contact.poisson_ratio = 0.25;
  h.preparation.contact = hertz;
  const PackingPreparation hb = PreparationFromRecord(PreparationRecord(h, hertz), hertz);
  CHECK(kernel::SamePreparationContacts(hb.contact, h.contact));
  CHECK(kernel::SamePreparationContacts(hb.preparation.contact, h.preparation.contact));

  // A linear job's records hold kn, ks and friction only, as before the other laws.
  const json linear = PreparationRecord(PackingPreparation{}, kernel::LinearContactParams{});
  CHECK(linear.size() == 10);
  CHECK(linear.count("run_rolling_friction") == 0);
  CHECK(linear.count("shear_modulus_Pa") == 0);
}

}  // namespace
}  // namespace triaxcal::calibrate
