#include "calibrate/study/batch.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

#include "calibrate/distributed/byte_archive.h"
#include "calibrate/distributed/ranks.h"
#include "calibrate/distributed/task_distribution.h"
#include "calibrate/io/checksum.h"
#include "calibrate/io/input_file.h"
#include "calibrate/io/output_files.h"
#include "calibrate/job/config.h"
#include "calibrate/output/build_info.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<std::string> kTopKeys = {"jobs"};
const std::vector<std::string> kJobKeys = {"kind", "job", "name", "threads"};

constexpr const char* kStatusFormat = "triaxcal-batch-job-status/1";

// Exit codes of a job's process (the commands' own, calibrate/main.cpp), and one the batch adds
// for an exception that is not bad input (main would report it as 1, which here means "finished
// with a failed simulation").
constexpr int kExitCompleted = 0;
constexpr int kExitRunsFailed = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitError = 3;
constexpr int kExitInterrupted = 130;  // 128 + SIGINT
constexpr int kExitTerminated = 143;   // 128 + SIGTERM
constexpr int kExitHangUp = 129;       // 128 + SIGHUP

bool ValidName(const std::string& name) {
  if (name.empty() || name[0] == '.' || name == "batch_summary.csv" ||
      name.size() > kMaxNameLength) {
    return false;
  }
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

// The bytes of `path`, or "" with *ok false when it cannot be read as an input file (missing,
// not a regular file, too large: a FIFO given as a job must not block the batch).
std::string ReadFile(const std::string& path, bool* ok) {
  try {
    std::string text = ReadInputFile(path, "file");
    *ok = true;
    return text;
  } catch (const ConfigError&) {
    *ok = false;
    return "";
  }
}

// FNV-1a, 64 bits, of a job file's bytes: a changed job file runs again.
std::string FileFingerprint(const std::string& path) {
  bool ok = false;
  const std::string text = ReadFile(path, &ok);
  return ok ? Fnv1a64Hex(text) : "unreadable";
}

std::string StatusOfExit(int code) {
  switch (code) {
    case kExitCompleted:
      return "completed";
    case kExitRunsFailed:
      return "runs_failed";
    case kExitBadInput:
      return "bad_input";
    case kExitError:
      return "error";
    case kExitInterrupted:
    case kExitTerminated:
    case kExitHangUp:
      return "stopped";
    default:
      return "crashed";
  }
}

// Finished jobs, whose outputs are complete: a rerun would give the same.
bool IsFinished(const std::string& status) {
  return status == "completed" || status == "runs_failed";
}

// What went wrong, from this attempt's part of the log (after byte `offset`): the last line a
// command wrote as an error ("triaxcal <command>: ..."), else the last non-empty line.
std::string FailureMessage(const std::string& path, std::size_t offset) {
  bool ok = false;
  const std::string text = ReadFile(path, &ok);
  if (!ok || offset >= text.size()) return "";
  std::string last, last_error, line;
  for (std::size_t k = offset; k <= text.size(); ++k) {
    if (k == text.size() || text[k] == '\n' || text[k] == '\r') {
      if (!line.empty()) last = line;
      if (line.rfind("triaxcal ", 0) == 0) last_error = line;
      line.clear();
    } else {
      line += text[k];
    }
  }
  return last_error.empty() ? last : last_error;
}

struct ChildExit {
  int exit_code = -1;  // -1: killed by a signal
  int signal = 0;
};

// Runs `entry(args)` in a child process with stdout and stderr appended to `log_path`, and waits.
// The child dies with the batch (PR_SET_PDEATHSIG): a killed batch leaves no job running on,
// holding its journal's lock.
ChildExit RunInChild(const CommandEntry& entry, const std::vector<std::string>& args,
                     const std::string& command, const std::string& log_path,
                     const std::function<void(int)>& on_job_process) {
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::system_error(errno, std::generic_category(), "batch: fork");
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    distributed::LeaveJobInChild();  // the job runs alone, whatever rank its batch is on
    if (::getppid() != parent) ::_exit(kExitInterrupted);  // the batch died before prctl
    const int log =
        ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_NOFOLLOW | O_CLOEXEC, 0644);
    const int null = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (log < 0 || null < 0) ::_exit(kExitError);
    ::dup2(null, STDIN_FILENO);
    ::dup2(log, STDOUT_FILENO);
    ::dup2(log, STDERR_FILENO);
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // keep stdout and stderr lines in order in the log
    int code = kExitError;
    // The error channels of calibrate/main.cpp.
    try {
      code = entry(args);
    } catch (const ConfigError& error) {
      std::fprintf(stderr, "triaxcal %s: %s\n", command.c_str(), error.what());
      code = kExitBadInput;
    } catch (const std::exception& error) {
      std::fprintf(stderr, "triaxcal %s: error: %s\n", command.c_str(), error.what());
      code = kExitError;
    }
    std::fflush(stdout);
    std::fflush(stderr);
    ::_exit(code);
  }
  if (on_job_process) on_job_process(pid);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::system_error(errno, std::generic_category(), "batch: waitpid");
  }
  if (on_job_process) on_job_process(0);
  ChildExit exit;
  if (WIFEXITED(status)) {
    exit.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    exit.signal = WTERMSIG(status);
  }
  return exit;
}

// Appends `text` to a job's log, never through a symbolic link (one planted in the batch's
// folder would have the log appended to a file elsewhere).
void AppendToLog(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::system_error(errno, std::generic_category(), "batch: cannot append to " + path);
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
}

// The status file of a job that finished in a previous invocation, if it still applies.
bool ReadPreviousOutcome(const std::string& path, const BatchJob& job, const std::string& print,
                         BatchJobOutcome* outcome) {
  bool ok = false;
  const std::string text = ReadFile(path, &ok);
  if (!ok) return false;
  const json status = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!status.is_object() || status.value("format", "") != kStatusFormat) return false;
  if (status.value("kind", "") != BatchJobKindName(job.kind) ||
      status.value("job", "") != job.job_path || status.value("job_fingerprint", "") != print) {
    return false;
  }
  const std::string previous = status.value("status", "");
  if (!IsFinished(previous)) return false;
  outcome->status = previous;
  outcome->exit_code = status.value("exit_code", -1);
  outcome->wall_time_s = status.value("wall_time_s", 0.0);
  outcome->message = status.value("message", "");
  outcome->from_previous_batch = true;
  return true;
}

std::string Now() {
  const std::time_t now = std::time(nullptr);
  char text[40];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", std::localtime(&now));
  return text;
}

}  // namespace

const char* BatchJobKindName(BatchJobKind kind) {
  switch (kind) {
    case BatchJobKind::kRun:
      return "run";
    case BatchJobKind::kSweep:
      return "sweep";
    case BatchJobKind::kCalibrate:
      return "calibrate";
  }
  return "unknown";
}

std::vector<BatchJob> ParseBatchJobs(const json& document, const std::string& list_dir) {
  const ConfigSection top(&document, "", kTopKeys);
  const json* jobs = top.Find("jobs");
  // The names are compared pairwise for repeats; 10,000 jobs are years of runs.
  constexpr std::size_t kMaxBatchJobs = 10000;
  if (jobs == nullptr || !jobs->is_array() || jobs->empty() || jobs->size() > kMaxBatchJobs) {
    throw ConfigError(
        "jobs" +
        (jobs == nullptr ? std::string(": required") : " = " + CutForMessage(jobs->dump())) +
        ": must be a list of 1 to " + std::to_string(kMaxBatchJobs) +
        " {\"kind\", \"job\"} objects");
  }
  std::vector<BatchJob> out;
  for (std::size_t i = 0; i < jobs->size(); ++i) {
    const ConfigSection s(&(*jobs)[i], "jobs[" + std::to_string(i) + "]", kJobKeys);
    BatchJob job;
    if (!s.Has("kind")) {
      throw ConfigError(s.KeyPath("kind") + ": required (\"run\", \"sweep\" or \"calibrate\")");
    }
    const std::string kind = s.String("kind", "");
    bool known = false;
    for (const BatchJobKind k :
         {BatchJobKind::kRun, BatchJobKind::kSweep, BatchJobKind::kCalibrate}) {
      if (kind == BatchJobKindName(k)) {
        job.kind = k;
        known = true;
      }
    }
    if (!known) {
      ConfigSection::FailValue(s.KeyPath("kind"), kind,
                               "must be \"run\", \"sweep\" or \"calibrate\"");
    }
    if (!s.Has("job")) throw ConfigError(s.KeyPath("job") + ": required (the job file's path)");
    const std::string path = s.String("job", "");
    if (path.empty()) ConfigSection::FailValue(s.KeyPath("job"), path, "must be a file path");
    fs::path resolved(path);
    if (resolved.is_relative()) resolved = fs::path(list_dir) / resolved;
    job.job_path = resolved.lexically_normal().string();
    job.name = s.String("name", fs::path(path).stem().string());
    if (!ValidName(job.name)) {
      ConfigSection::FailValue(s.KeyPath("name"), job.name,
                               "must be a folder name of 1 to " + std::to_string(kMaxNameLength) +
                                   " letters, digits, '.', '_' and '-' not starting with '.'" +
                                   std::string(s.Has("name") ? ""
                                                             : " (give one: the job file's "
                                                               "stem is not)"));
    }
    for (std::size_t j = 0; j < out.size(); ++j) {
      if (out[j].name == job.name) {
        ConfigSection::FailValue(s.KeyPath("name"), job.name,
                                 "repeats the name of jobs[" + std::to_string(j) +
                                     "] (give each job a distinct \"name\")");
      }
    }
    job.threads = static_cast<int>(s.Integer("threads", 0, 1, 1024));
    out.push_back(job);
  }
  return out;
}

namespace {

// A job's outcome as bytes, for rank 0 of an MPI job when another rank ran the job.
template <class Io>
void OutcomeFields(Io& io, BatchJobOutcome& o) {
  io(o.name, o.kind, o.job_path, o.status, o.exit_code, o.wall_time_s, o.from_previous_batch,
     o.out_dir, o.message);
}

std::string EncodeOutcome(BatchJobOutcome outcome) {
  distributed::ByteWriter w;
  OutcomeFields(w, outcome);
  return w.Take();
}

BatchJobOutcome DecodeOutcome(const std::string& bytes) {
  BatchJobOutcome outcome;
  distributed::ByteReader r(bytes);
  OutcomeFields(r, outcome);
  r.ExpectEnd();
  return outcome;
}

}  // namespace

std::vector<BatchJob> LoadBatchJobs(const std::string& path) {
  const std::string text = ReadInputFile(path, "job list");
  try {
    const std::string dir = fs::path(path).parent_path().string();
    return ParseBatchJobs(ParseJobText(text), dir.empty() ? "." : dir);
  } catch (const ConfigError& error) {
    throw ConfigError(path + ": " + error.what());
  }
}

std::vector<BatchJobOutcome> RunBatch(const std::vector<BatchJob>& jobs, const std::string& out_dir,
                                      const BatchRunOptions& options) {
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  const fs::path out(out_dir);
  std::error_code error;
  if (fs::exists(out) && !fs::is_directory(out)) {
    throw ConfigError("batch --out " + out_dir + ": exists and is not a directory");
  }
  if (fs::exists(out)) RefuseSymbolicLinksInside("batch", out_dir);
  distributed::Barrier();  // every rank has looked at --out before rank 0 writes into it
  fs::create_directories(out, error);
  if (error) throw ConfigError("batch --out " + out_dir + ": cannot create: " + error.message());

  // One job, from its skip check to its status file; the caller stops after a "stopped" one.
  auto base_outcome = [&](std::size_t i) {
    BatchJobOutcome outcome;
    outcome.name = jobs[i].name;
    outcome.kind = jobs[i].kind;
    outcome.job_path = jobs[i].job_path;
    outcome.out_dir = (out / jobs[i].name).string();
    return outcome;
  };
  auto label_of = [&](std::size_t i) {
    return "[" + std::to_string(i + 1) + "/" + std::to_string(jobs.size()) + "] " +
           BatchJobKindName(jobs[i].kind) + " " + jobs[i].name;
  };
  auto run_job = [&](std::size_t i) {
    const BatchJob& job = jobs[i];
    BatchJobOutcome outcome = base_outcome(i);
    const std::string label = label_of(i);
    std::error_code error;
    const std::string status_path = (out / (job.name + ".status.json")).string();
    const std::string log_path = (out / (job.name + ".log")).string();
    const std::string print = FileFingerprint(job.job_path);
    if (ReadPreviousOutcome(status_path, job, print, &outcome)) {
      log(label + ": " + outcome.status + " in a previous batch, skipped");
      return outcome;
    }

    const auto found = options.commands.find(job.kind);
    std::vector<std::string> args = {job.job_path, "--out", outcome.out_dir};
    if (job.threads > 0) {
      args.push_back("--threads");
      args.push_back(std::to_string(job.threads));
    }
    if (job.kind == BatchJobKind::kRun) {
      // `triaxcal run` writes into a new directory: a run that did not finish starts over.
      fs::remove_all(outcome.out_dir, error);
    }
    const std::size_t log_offset =
        fs::exists(log_path) ? static_cast<std::size_t>(fs::file_size(log_path)) : 0;
    {
      std::string header = "=== " + Now() + ": triaxcal " + BatchJobKindName(job.kind);
      for (const std::string& a : args) header += " " + a;
      AppendToLog(log_path, header + "\n");
    }
    log(label + ": started (log " + log_path + ")");
    const auto start = std::chrono::steady_clock::now();
    int killed_by = 0;
    if (found == options.commands.end() || !found->second) {
      AppendToLog(log_path, std::string("triaxcal ") + BatchJobKindName(job.kind) +
                                ": this build has no such command\n");
      outcome.exit_code = kExitBadInput;
    } else {
      const ChildExit exit = RunInChild(found->second, args, BatchJobKindName(job.kind), log_path,
                                        options.on_job_process);
      outcome.exit_code = exit.exit_code;
      killed_by = exit.signal;
      if (exit.signal != 0) {
        AppendToLog(log_path, "triaxcal batch: the job's process was killed by signal " +
                                  std::to_string(exit.signal) + " (" + strsignal(exit.signal) +
                                  ")\n");
      }
    }
    outcome.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    outcome.status = outcome.exit_code >= 0 ? StatusOfExit(outcome.exit_code)
                     : (killed_by == SIGINT || killed_by == SIGTERM || killed_by == SIGHUP)
                         ? "stopped"
                         : "crashed";
    if (outcome.status != "completed") outcome.message = FailureMessage(log_path, log_offset);
    const json status = {{"format", kStatusFormat},
                         {kBuildInfoKey, BuildInfoJson()},
                         {"name", job.name},
                         {"kind", BatchJobKindName(job.kind)},
                         {"job", job.job_path},
                         {"job_fingerprint", print},
                         {"status", outcome.status},
                         {"exit_code", outcome.exit_code},
                         {"wall_time_s", outcome.wall_time_s},
                         {"message", outcome.message},
                         {"finished_at", Now()}};
    WriteFilesAtomically({{status_path, status.dump(2) + "\n"}});
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, " (%.1f s)", outcome.wall_time_s);
    log(label + ": " + outcome.status + seconds +
        (outcome.message.empty() ? "" : ": " + outcome.message));
    return outcome;
  };

  std::vector<BatchJobOutcome> outcomes;
  bool stopped = false;
  if (distributed::Distributed()) {
    // An MPI job: the jobs over the ranks, one at a time on each, in list order; the rank that
    // runs a job writes its log and status file, rank 0 the summary.
    outcomes.resize(jobs.size());
    std::vector<bool> ran(jobs.size(), false);
    distributed::DistributeTasks(
        jobs.size(), 1, [&](std::size_t i) { return EncodeOutcome(run_job(i)); },
        [&](std::size_t i, const std::string& bytes) {
          outcomes[i] = DecodeOutcome(bytes);
          ran[i] = true;
          if (outcomes[i].status == "stopped") stopped = true;
        },
        [&] { return !stopped && (!options.keep_going || options.keep_going()); }, {});
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (ran[i]) continue;
      outcomes[i] = base_outcome(i);
      outcomes[i].status = "not_started";
    }
  } else {
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (stopped || (options.keep_going && !options.keep_going())) {
        stopped = true;
        BatchJobOutcome outcome = base_outcome(i);
        outcome.status = "not_started";
        outcomes.push_back(outcome);
        continue;
      }
      outcomes.push_back(run_job(i));
      if (outcomes.back().status == "stopped") stopped = true;
    }
  }
  WriteFilesAtomically({{(out / "batch_summary.csv").string(), BatchSummaryCsv(outcomes)}});
  return outcomes;
}

std::string BatchSummaryCsv(const std::vector<BatchJobOutcome>& outcomes) {
  std::string out =
      "index,name,kind,job,status,exit_code,wall_time_s,from_previous_batch,out_dir,message\n";
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    const BatchJobOutcome& o = outcomes[i];
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.3f", o.wall_time_s);
    out += std::to_string(i) + "," + CsvTextCell(o.name) + "," + BatchJobKindName(o.kind) + "," +
           CsvTextCell(o.job_path) + "," + o.status + "," +
           (o.exit_code >= 0 ? std::to_string(o.exit_code) : std::string()) + "," + seconds + "," +
           (o.from_previous_batch ? "true" : "false") + "," + CsvTextCell(o.out_dir) + "," +
           CsvTextCell(o.message) + "\n";
  }
  return out;
}

}  // namespace triaxcal::calibrate
