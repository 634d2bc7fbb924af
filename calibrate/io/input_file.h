// Reading the files the commands are given (job, sweep and batch files, lab metadata and curves)
// without trusting them: only a regular file of at most kMaxInputFileBytes is read, so a
// directory, a FIFO or /dev/zero given as a path is refused naming it instead of blocking the
// command or filling its memory; and a JSON error is described by line, column and key.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

namespace triaxcal::calibrate {

// 64 MiB. The largest input the project ships or writes is a lab curve CSV of a few hundred kB
// (data/lab/) and a packing of a few MB; a 64 MiB file is a hundred times the largest real one,
// and reading it costs well under a second, so the limit only stops what is not an input.
constexpr std::size_t kMaxInputFileBytes = std::size_t{64} << 20;

// A packing (sample.packing_file) may be far larger than a job: 1 GiB holds some 10 million
// spheres as CSV (about 100 bytes a line), twice the largest sample a job may ask for.
constexpr std::size_t kMaxPackingFileBytes = std::size_t{1} << 30;

// Throws as ReadInputFile does unless `path` is a regular file of at most `max_bytes`; reads
// nothing. For files another module reads (a packing, read by the kernel).
void CheckInputFile(const std::string& path, const std::string& what,
                    std::size_t max_bytes = kMaxInputFileBytes);

// The bytes of `path`. Throws ConfigError "<path>: cannot read the <what>: <reason>" when it
// cannot be opened, "<path>: not a regular file (a directory)" when it is a directory, FIFO,
// device or socket (checked with stat before opening, so a FIFO never blocks), and
// "<path>: larger than 64 MiB (<size> bytes)" past the limit (checked again while reading).
std::string ReadInputFile(const std::string& path, const std::string& what);

// One line for a JSON text that nlohmann::json rejected with `error`: "invalid JSON: " and the
// parser's reason (which gives the line and column), and, where the failure lies under a key,
// " (at key 'a.b[2]')". A number too large for a double (1e999: nlohmann's "number overflow", which
// it reports without a position) reads "line L, column C: number 1e999 is out of range of a double
// (at key ...)". The offending token is cut as by CutForMessage.
std::string DescribeJsonError(const std::string& text, const nlohmann::json::exception& error);

// At most kMaxQuotedCharacters of `text` for an error message: a longer text (a 1 MB key, a
// 5 MB string value) is cut to its first kMaxQuotedCharacters bytes (less, not to split a UTF-8
// character) followed by "... (<n> characters)" (n in bytes), so a message stays one readable line
// and says how long the text was.
inline constexpr std::size_t kMaxQuotedCharacters = 200;
std::string CutForMessage(const std::string& text);

}  // namespace triaxcal::calibrate
