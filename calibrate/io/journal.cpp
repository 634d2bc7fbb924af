#include "calibrate/io/journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <optional>
#include <system_error>
#include <utility>

#include "calibrate/distributed/ranks.h"
#include "calibrate/io/checksum.h"

namespace triaxcal::calibrate {
namespace {

constexpr int kFormatVersion = 1;
constexpr char kFormatName[] = "triaxcal-journal";
// Every header starts with these bytes (ordered_json keeps "format" first), which tells a torn
// header apart from a file that is not a journal.
constexpr char kHeaderStart[] = "{\"format\":\"triaxcal-journal\"";

[[noreturn]] void ThrowSystemError(const std::string& path, const char* what) {
  throw std::system_error(errno, std::generic_category(),
                          "journal '" + path + "': " + std::string(what));
}

std::uint64_t Bits(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

std::vector<std::uint64_t> BitsOf(const std::vector<double>& x) {
  std::vector<std::uint64_t> bits(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) bits[i] = Bits(x[i]);
  return bits;
}

// Parses 16 hex digits into a double's bits; nullopt if malformed.
std::optional<double> HexToDouble(const nlohmann::json& text) {
  if (!text.is_string()) return std::nullopt;
  const std::string& hex = text.get_ref<const std::string&>();
  if (hex.size() != 16) return std::nullopt;
  std::uint64_t bits = 0;
  for (char c : hex) {
    int digit = 0;
    if (c >= '0' && c <= '9') {
      digit = c - '0';
    } else if (c >= 'a' && c <= 'f') {
      digit = c - 'a' + 10;
    } else {
      return std::nullopt;
    }
    bits = (bits << 4) | static_cast<std::uint64_t>(digit);
  }
  double value = 0.0;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

std::string HeaderLine(const std::string& fingerprint) {
  nlohmann::ordered_json header;
  header["format"] = kFormatName;
  header["version"] = kFormatVersion;
  header["type"] = "header";
  header["fingerprint"] = fingerprint;
  return header.dump() + "\n";
}

// A record line ends with its checksum, the FNV-1a hash of the line's text without it:
//   {...,"x_bits":[...],"checksum":"0123456789abcdef"}
// so that a line changed after it was written (an edited digit, a damaged block) is told from
// one the calibration wrote, which a parse alone cannot do. Lines written before the checksum
// existed have none and are read as they always were.
constexpr char kChecksumKey[] = ",\"checksum\":\"";
constexpr std::size_t kChecksumDigits = 16;

std::string WithChecksum(const std::string& object_text) {
  TRIAXCAL_CHECK(!object_text.empty() && object_text.back() == '}');
  return object_text.substr(0, object_text.size() - 1) + kChecksumKey + Fnv1a64Hex(object_text) +
         "\"}";
}

// The line's checksum, or nullopt for a line without one; sets *matches to whether it is the
// hash of the rest of the line.
std::optional<std::string> LineChecksum(const std::string& text, bool* matches) {
  const std::size_t suffix = std::strlen(kChecksumKey) + kChecksumDigits + 2;  // + "}
  if (text.size() < suffix + 1) return std::nullopt;
  const std::size_t start = text.size() - suffix;
  if (text.compare(start, std::strlen(kChecksumKey), kChecksumKey) != 0 ||
      text.compare(text.size() - 2, 2, "\"}") != 0) {
    return std::nullopt;
  }
  const std::string checksum = text.substr(start + std::strlen(kChecksumKey), kChecksumDigits);
  *matches = Fnv1a64Hex(text.substr(0, start) + "}") == checksum;
  return checksum;
}

std::string RecordLine(const JournalRecord& record) {
  nlohmann::json line;
  line["index"] = record.index;
  line["x"] = record.x;  // Readable copy; non-finite values become null.
  nlohmann::json x_bits = nlohmann::json::array();
  for (double value : record.x) x_bits.push_back(DoubleBitsHex(value));
  line["x_bits"] = std::move(x_bits);
  line["value"] = record.value;
  line["value_bits"] = DoubleBitsHex(record.value);
  line["status"] = record.status;
  line["wall_time_s"] = record.wall_time_s;
  line["payload"] = record.payload;
  return WithChecksum(line.dump()) + "\n";
}

// A line that failed to parse, with the reason; the caller decides whether it may be discarded.
struct LineError {
  std::string reason;
};

// Parses the header line; returns its fingerprint or sets *error.
std::string ParseHeader(const std::string& text, std::optional<LineError>* error) {
  nlohmann::json header = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (header.is_discarded() || !header.is_object()) {
    *error = LineError{"not a JSON object"};
    return "";
  }
  const nlohmann::json& format = header["format"];
  const nlohmann::json& type = header["type"];
  if (format != kFormatName || type != "header") {
    *error = LineError{"not a triaxcal journal header"};
    return "";
  }
  const nlohmann::json& version = header["version"];
  if (!version.is_number_integer() || version.get<int>() != kFormatVersion) {
    *error = LineError{"journal version " + version.dump() + ": this build reads version " +
                       std::to_string(kFormatVersion)};
    return "";
  }
  const nlohmann::json& fingerprint = header["fingerprint"];
  if (!fingerprint.is_string()) {
    *error = LineError{"header has no fingerprint string"};
    return "";
  }
  return fingerprint.get<std::string>();
}

// Parses one record line; `expected_index` is its position among the records.
JournalRecord ParseRecord(const std::string& text, int expected_index,
                          std::optional<LineError>* error) {
  JournalRecord record;
  bool checksum_matches = false;
  if (LineChecksum(text, &checksum_matches) && !checksum_matches) {
    *error = LineError{"checksum mismatch: the line was changed after it was written"};
    return record;
  }
  nlohmann::json line = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (line.is_discarded() || !line.is_object()) {
    *error = LineError{"not a JSON object"};
    return record;
  }
  const nlohmann::json& index = line["index"];
  if (!index.is_number_integer() || index.get<long long>() != expected_index) {
    *error = LineError{"index " + index.dump() + ", expected " + std::to_string(expected_index)};
    return record;
  }
  record.index = expected_index;
  const nlohmann::json& x_bits = line["x_bits"];
  const nlohmann::json& x = line["x"];
  if (!x_bits.is_array() || !x.is_array() || x.size() != x_bits.size()) {
    *error = LineError{"x and x_bits must be arrays of equal size"};
    return record;
  }
  for (const nlohmann::json& hex : x_bits) {
    const std::optional<double> value = HexToDouble(hex);
    if (!value) {
      *error = LineError{"x_bits entry " + hex.dump() + " is not 16 lower-case hex digits"};
      return record;
    }
    record.x.push_back(*value);
  }
  const std::optional<double> value = HexToDouble(line["value_bits"]);
  if (!value) {
    *error =
        LineError{"value_bits " + line["value_bits"].dump() + " is not 16 lower-case hex digits"};
    return record;
  }
  record.value = *value;
  const nlohmann::json& status = line["status"];
  const nlohmann::json& wall_time = line["wall_time_s"];
  if (!status.is_string() || !wall_time.is_number() || !line.contains("payload")) {
    *error = LineError{"status (string), wall_time_s (number) and payload are required"};
    return record;
  }
  record.status = status.get<std::string>();
  record.wall_time_s = wall_time.get<double>();
  record.payload = line["payload"];
  return record;
}

// A torn first line may be discarded only if it could be the start of our header: a stray file
// (someone's results.json) must not be truncated by Open.
bool CouldBeTornHeader(const std::string& text) {
  const std::string start = kHeaderStart;
  if (text.find_first_not_of('\0') == std::string::npos) return true;  // Zero-filled by a crash.
  return text.compare(0, start.size(), start) == 0 || start.compare(0, text.size(), text) == 0;
}

struct ParsedJournal {
  JournalContents contents;
  bool has_header = false;
  // Bytes up to and including the newline of the last good line.
  std::size_t good_length = 0;
};

ParsedJournal ParseJournal(const std::string& path, const std::string& text) {
  ParsedJournal parsed;
  std::size_t start = 0;
  int line_number = 0;
  while (start < text.size()) {
    ++line_number;
    const std::size_t newline = text.find('\n', start);
    const bool terminated = newline != std::string::npos;
    const std::size_t end = terminated ? newline : text.size();
    const bool last = !terminated || end + 1 == text.size();
    const std::string line = text.substr(start, end - start);

    std::optional<LineError> error;
    if (line_number == 1) {
      parsed.contents.fingerprint = ParseHeader(line, &error);
    } else {
      JournalRecord record =
          ParseRecord(line, static_cast<int>(parsed.contents.records.size()), &error);
      if (!error) parsed.contents.records.push_back(std::move(record));
    }
    // One write() per line: a line without its newline is an interrupted append, even if what
    // made it to disk happens to parse.
    if (!error && !terminated) {
      if (line_number > 1) parsed.contents.records.pop_back();
      error = LineError{"no final newline (interrupted append)"};
    }
    if (error) {
      const bool discardable = last && (line_number > 1 || CouldBeTornHeader(line));
      if (!discardable) {
        throw JournalError("journal '" + path + "' line " + std::to_string(line_number) + ": " +
                           error->reason +
                           (line_number == 1 ? " (is this a triaxcal journal?)" : ""));
      }
      parsed.contents.discarded_lines = 1;
      break;
    }
    if (line_number == 1) parsed.has_header = true;
    parsed.good_length = end + 1;
    start = end + 1;
  }
  return parsed;
}

std::string ReadAll(int fd, const std::string& path) {
  std::string text;
  char buffer[1 << 16];
  off_t offset = 0;
  while (true) {
    const ssize_t n = ::pread(fd, buffer, sizeof buffer, offset);
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowSystemError(path, "read");
    }
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
    offset += n;
  }
  return text;
}

// Writes all of `bytes`: normally one write() call; the loop only finishes a short write.
void WriteAll(int fd, const std::string& bytes, const std::string& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowSystemError(path, "write");
    }
    done += static_cast<std::size_t>(n);
  }
}

// Makes a newly created file's directory entry durable. Best effort: some file systems refuse
// fsync on a directory, and the data itself is already synced.
void SyncParentDirectory(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string directory = slash == std::string::npos ? "." : path.substr(0, slash + 1);
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Opens the journal without following a symbolic link: a link in its place (planted in a folder
// to be resumed) would have the evaluations appended to a file elsewhere. A link is bad input.
int OpenNoFollow(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_NOFOLLOW, 0644);
  if (fd >= 0) return fd;
  if (errno == ELOOP) {
    throw JournalError("journal '" + path +
                       "' is a symbolic link; a journal is never read or written through one");
  }
  ThrowSystemError(path, "open");
}

}  // namespace

JournalContents ReadJournal(const std::string& path) {
  const int fd = OpenNoFollow(path, O_RDONLY | O_CLOEXEC);
  std::string text;
  try {
    text = ReadAll(fd, path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  ParsedJournal parsed = ParseJournal(path, text);
  if (!parsed.has_header) {
    throw JournalError("journal '" + path + "' has no complete header line");
  }
  return std::move(parsed.contents);
}

Journal Journal::Open(const std::string& path, const std::string& fingerprint) {
  if (!distributed::Distributed()) return OpenForAppending(path, fingerprint);
  // An MPI job: every rank opens its journal at the same point of the same command. Rank 0 opens
  // it (creating or repairing it) and appends; the others read it once rank 0 has, and keep what
  // they would have appended in memory, so that every rank replays the same evaluations.
  if (distributed::IsRoot()) {
    Journal journal = OpenForAppending(path, fingerprint);
    distributed::Barrier();
    return journal;
  }
  distributed::Barrier();
  JournalContents contents = ReadJournal(path);
  if (contents.fingerprint != fingerprint) {
    throw JournalError("journal '" + path + "' was written for job fingerprint '" +
                       contents.fingerprint + "', but this job's fingerprint is '" + fingerprint +
                       "': use a new journal or the job that wrote it");
  }
  Journal journal;
  journal.path_ = path;
  journal.fingerprint_ = fingerprint;
  journal.discarded_lines_ = contents.discarded_lines;
  journal.records_ = std::move(contents.records);
  for (std::size_t i = 0; i < journal.records_.size(); ++i) journal.Index(i);
  return journal;
}

Journal Journal::OpenForAppending(const std::string& path, const std::string& fingerprint) {
  Journal journal;
  journal.path_ = path;
  journal.fd_ = OpenNoFollow(path, O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC);
  if (::flock(journal.fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK) {
      throw JournalError("journal '" + path + "' is in use by another process");
    }
    ThrowSystemError(path, "flock");
  }

  const std::string text = ReadAll(journal.fd_, path);
  ParsedJournal parsed = ParseJournal(path, text);
  if (parsed.good_length < text.size()) {
    // Cut the damaged last line so that the next append starts a clean line.
    if (::ftruncate(journal.fd_, static_cast<off_t>(parsed.good_length)) != 0) {
      ThrowSystemError(path, "ftruncate");
    }
    if (::fsync(journal.fd_) != 0) ThrowSystemError(path, "fsync");
  }
  journal.discarded_lines_ = parsed.contents.discarded_lines;

  if (!parsed.has_header) {
    WriteAll(journal.fd_, HeaderLine(fingerprint), path);
    if (::fsync(journal.fd_) != 0) ThrowSystemError(path, "fsync");
    SyncParentDirectory(path);
    journal.fingerprint_ = fingerprint;
    return journal;
  }
  if (parsed.contents.fingerprint != fingerprint) {
    throw JournalError("journal '" + path + "' was written for job fingerprint '" +
                       parsed.contents.fingerprint + "', but this job's fingerprint is '" +
                       fingerprint + "': use a new journal or the job that wrote it");
  }
  journal.fingerprint_ = fingerprint;
  journal.records_ = std::move(parsed.contents.records);
  for (std::size_t i = 0; i < journal.records_.size(); ++i) journal.Index(i);
  return journal;
}

Journal::Journal(Journal&& other) noexcept { *this = std::move(other); }

Journal& Journal::operator=(Journal&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fingerprint_ = std::move(other.fingerprint_);
    fd_ = std::exchange(other.fd_, -1);
    records_ = std::move(other.records_);
    position_by_bits_ = std::move(other.position_by_bits_);
    discarded_lines_ = other.discarded_lines_;
  }
  return *this;
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);  // Also releases the flock.
}

const JournalRecord& Journal::Append(const std::vector<double>& x, const EvaluationOutcome& outcome,
                                     double wall_time_s) {
  JournalRecord record;
  record.index = static_cast<int>(records_.size());
  record.x = x;
  record.value = outcome.value;
  record.status = outcome.status;
  record.wall_time_s = wall_time_s;
  record.payload = outcome.payload;
  if (fd_ < 0) {  // a rank other than 0 of an MPI job (Open): rank 0 writes the line
    TRIAXCAL_CHECK(distributed::Distributed());
    records_.push_back(std::move(record));
    Index(records_.size() - 1);
    return records_.back();
  }
  const std::string line = RecordLine(record);

  struct stat before;
  if (::fstat(fd_, &before) != 0) ThrowSystemError(path_, "fstat");
  try {
    WriteAll(fd_, line, path_);
    if (::fsync(fd_) != 0) ThrowSystemError(path_, "fsync");
  } catch (const std::system_error&) {
    // Do not leave a partial line for the next append to extend into mid-file corruption.
    if (::ftruncate(fd_, before.st_size) == 0) ::fsync(fd_);
    throw;
  }
  records_.push_back(std::move(record));
  Index(records_.size() - 1);
  return records_.back();
}

const JournalRecord* Journal::Find(const std::vector<double>& x) const {
  const auto found = position_by_bits_.find(BitsOf(x));
  return found == position_by_bits_.end() ? nullptr : &records_[found->second];
}

void Journal::Index(std::size_t position) {
  // emplace keeps the first record of a repeated point.
  position_by_bits_.emplace(BitsOf(records_[position].x), position);
}

JournaledObjective::JournaledObjective(Function objective, Journal* journal)
    : objective_(std::move(objective)), journal_(journal) {
  TRIAXCAL_CHECK(journal_ != nullptr);
}

double JournaledObjective::Evaluate(const std::vector<double>& x) {
  if (const JournalRecord* record = journal_->Find(x)) {
    ++replayed_evaluations_;
    return record->value;
  }
  const auto start = std::chrono::steady_clock::now();
  const EvaluationOutcome outcome = objective_(x);
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  journal_->Append(x, outcome, outcome.seconds_before + elapsed.count());
  ++computed_evaluations_;
  return outcome.value;
}

std::function<double(const std::vector<double>&)> JournaledObjective::AsObjective() {
  return [this](const std::vector<double>& x) { return Evaluate(x); };
}

}  // namespace triaxcal::calibrate
