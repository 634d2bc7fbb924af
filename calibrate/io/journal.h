// An append-only journal of objective evaluations (JSON Lines), so that a killed calibration
// resumes without recomputing the DEM runs it had finished.
//
// File format, one JSON object per line:
//   line 1:  {"format":"triaxcal-journal","version":1,"type":"header","fingerprint":"..."}
//   line 2+: {"index":0,"x":[...],"x_bits":["3ff0000000000000",...],"value":...,
//             "value_bits":"...","status":"ok","wall_time_s":...,"payload":{...}}
// x and value are also stored as the hex of their IEEE-754 bits: the bits are what is read back,
// so a replayed point matches exactly (JSON writes inf and NaN as null).
//
// Crash safety: each record goes to the file in one write() of the whole line, followed by
// fsync(), so a SIGKILL or power loss at any moment loses at most the line being written. On
// opening, a damaged LAST line is discarded (and cut off before the next append); damage on any
// other line is an error, because it cannot come from an interrupted append.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {

// A journal that is corrupt, belongs to another job, or is not a journal. A ConfigError, since it
// is bad input to the command (exit code 2). The message names the file and, for corruption, the
// 1-based line. I/O failures (open, write, fsync) are std::system_error instead.
class JournalError : public ConfigError {
 public:
  explicit JournalError(const std::string& message) : ConfigError(message) {}
};

// What one evaluation produced: the objective value the optimiser sees, a status ("ok" or the
// objective's failure status, e.g. "servo-not-converged" with a penalty value), and anything the
// objective wants kept for the report (per-condition metrics).
struct EvaluationOutcome {
  double value = 0.0;
  std::string status = "ok";
  nlohmann::json payload;
  // Seconds spent on this evaluation before the objective was called (its share of a batch run
  // ahead of it), added to the time the journal records.
  double seconds_before = 0.0;
};

// One journal line after the header.
struct JournalRecord {
  // 0-based position among the records; equals the number of records before it.
  int index = 0;
  // The point evaluated, in the optimiser's scaling, bit-exact.
  std::vector<double> x;
  // Objective value, bit-exact (may be non-finite).
  double value = 0.0;
  std::string status;
  // Seconds the evaluation took (steady clock).
  double wall_time_s = 0.0;
  nlohmann::json payload;
};

// A journal read without opening it for writing.
struct JournalContents {
  std::string fingerprint;
  std::vector<JournalRecord> records;
  // Damaged last lines dropped while reading: 0 or 1.
  int discarded_lines = 0;
};

// Reads a journal. Throws JournalError for a missing header, corruption before the last line, or
// a file that is not a journal; std::system_error if it cannot be read.
JournalContents ReadJournal(const std::string& path);

// The writable journal of one calibration job. Move-only; not thread-safe. Holds an exclusive
// flock() on the file, so a second process cannot append to the same journal.
class Journal {
 public:
  // Opens the journal at `path` for `fingerprint` (a string identifying the job, e.g. a hash of
  // its resolved configuration). A missing or empty file is created with a header. An existing one
  // is read (see ReadJournal), a damaged last line is cut off, and its fingerprint must equal
  // `fingerprint`, otherwise JournalError naming both.
  // In an MPI job (calibrate/distributed/ranks.h) every rank calls it at the same point: rank 0
  // opens the file so; the others read it after rank 0 did and append in memory only.
  static Journal Open(const std::string& path, const std::string& fingerprint);

  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&& other) noexcept;
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;
  ~Journal();

  // Appends one record (its index is records().size()), written and fsync()ed before returning.
  // Throws std::system_error if the write or fsync fails; the record is then not kept.
  const JournalRecord& Append(const std::vector<double>& x, const EvaluationOutcome& outcome,
                              double wall_time_s);

  // The first record whose x is bitwise equal to `x`, or nullptr.
  const JournalRecord* Find(const std::vector<double>& x) const;

  const std::vector<JournalRecord>& records() const { return records_; }
  const std::string& path() const { return path_; }
  const std::string& fingerprint() const { return fingerprint_; }
  // Damaged last lines cut off when the journal was opened: 0 or 1.
  int discarded_lines() const { return discarded_lines_; }

 private:
  Journal() = default;
  static Journal OpenForAppending(const std::string& path, const std::string& fingerprint);
  void Index(std::size_t position);

  std::string path_;
  std::string fingerprint_;
  int fd_ = -1;
  std::vector<JournalRecord> records_;
  std::map<std::vector<std::uint64_t>, std::size_t> position_by_bits_;
  int discarded_lines_ = 0;
};

// Wraps an objective with a journal: a point already in the journal gets its journaled value
// back without calling the objective; a new point is computed, appended (durably) and returned.
// A resumed optimisation replays the same deterministic optimiser from the start, so it asks for
// the journaled points in the same order and computes only what the killed run had not finished.
//
// An exception from the objective propagates and nothing is journaled for that point.
class JournaledObjective {
 public:
  using Function = std::function<EvaluationOutcome(const std::vector<double>& x)>;

  // `journal` must outlive this object.
  JournaledObjective(Function objective, Journal* journal);

  double Evaluate(const std::vector<double>& x);

  // A callable for Minimize that refers to this object (which must outlive it).
  std::function<double(const std::vector<double>&)> AsObjective();

  // Points computed by the objective, and points answered from the journal.
  int computed_evaluations() const { return computed_evaluations_; }
  int replayed_evaluations() const { return replayed_evaluations_; }

 private:
  Function objective_;
  Journal* journal_;
  int computed_evaluations_ = 0;
  int replayed_evaluations_ = 0;
};

}  // namespace triaxcal::calibrate
