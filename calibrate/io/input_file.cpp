#include "calibrate/io/input_file.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

using json = nlohmann::json;

// nlohmann's exception id for a number that does not fit a double ("number overflow").
constexpr int kNumberOverflowId = 406;

const char* FileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a plain file";
}

std::string TooLarge(const std::string& path, unsigned long long bytes, std::size_t max_bytes) {
  return path + ": larger than " + std::to_string(max_bytes >> 20) + " MiB (" +
         std::to_string(bytes) + " bytes); not an input this command reads";
}

// A SAX pass that keeps only where it is: the key path of the value being read, and, at the
// first error, that path, the byte position and the token. Run only after the DOM parser failed,
// so a good file is parsed once.
class ErrorLocator : public json::json_sax_t {
 public:
  bool null() override { return Value(); }
  bool boolean(bool) override { return Value(); }
  bool number_integer(number_integer_t) override { return Value(); }
  bool number_unsigned(number_unsigned_t) override { return Value(); }
  bool number_float(number_float_t, const string_t&) override { return Value(); }
  bool string(string_t&) override { return Value(); }
  bool binary(binary_t&) override { return Value(); }
  bool start_object(std::size_t) override { return Open(true); }
  bool end_object() override { return Close(); }
  bool start_array(std::size_t) override { return Open(false); }
  bool end_array() override { return Close(); }
  bool key(string_t& name) override {
    if (!frames_.empty()) frames_.back().key = name;
    return true;
  }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception&) override {
    failed_ = true;
    position_ = position;
    token_ = last_token;
    path_ = Path();
    return false;
  }

  bool failed() const { return failed_; }
  std::size_t position() const { return position_; }
  const std::string& token() const { return token_; }
  const std::string& path() const { return path_; }

 private:
  struct Frame {
    bool is_object = false;
    std::string key;
    std::size_t values = 0;  // values read so far in an array
  };

  bool Value() {
    if (!frames_.empty() && !frames_.back().is_object) ++frames_.back().values;
    return true;
  }
  bool Open(bool is_object) {
    Value();
    frames_.push_back(Frame{is_object, "", 0});
    return true;
  }
  bool Close() {
    if (!frames_.empty()) frames_.pop_back();
    return true;
  }
  // The path of the value being read when the error struck: in an array, the element after the
  // last one read; in an enclosing array, the element that is open.
  std::string Path() const {
    std::string path;
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      const Frame& f = frames_[i];
      if (f.is_object) {
        if (f.key.empty()) continue;
        path += (path.empty() ? "" : ".") + f.key;
      } else {
        const bool innermost = i + 1 == frames_.size();
        path += "[" + std::to_string(innermost ? f.values : f.values - 1) + "]";
      }
    }
    return path;
  }

  std::vector<Frame> frames_;
  bool failed_ = false;
  std::size_t position_ = 0;
  std::string token_;
  std::string path_;
};

}  // namespace

void CheckInputFile(const std::string& given_path, const std::string& what, std::size_t max_bytes) {
  const std::string path = CutForMessage(given_path);  // for the messages
  struct stat info {};
  if (::stat(given_path.c_str(), &info) != 0) {
    throw ConfigError(path + ": cannot read the " + what + ": " + std::strerror(errno));
  }
  if (!S_ISREG(info.st_mode)) {
    throw ConfigError(path + ": not a regular file (" + FileKind(info.st_mode) + "); the " + what +
                      " must be one");
  }
  if (static_cast<unsigned long long>(info.st_size) > max_bytes) {
    throw ConfigError(TooLarge(path, static_cast<unsigned long long>(info.st_size), max_bytes));
  }
}

std::string ReadInputFile(const std::string& given_path, const std::string& what) {
  CheckInputFile(given_path, what);
  const std::string path = CutForMessage(given_path);  // for the messages
  std::ifstream in(given_path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot read the " + what + ": " + std::strerror(errno));
  // Read in pieces and checked again on the way: the file may grow between stat and read.
  std::string text;
  char piece[1 << 16];
  while (in.read(piece, sizeof piece) || in.gcount() > 0) {
    text.append(piece, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxInputFileBytes) {
      throw ConfigError(TooLarge(path, text.size(), kMaxInputFileBytes));
    }
  }
  if (in.bad()) throw ConfigError(path + ": read error in the " + what);
  return text;
}

std::string DescribeJsonError(const std::string& text, const json::exception& error) {
  ErrorLocator locator;
  json::sax_parse(text, &locator);
  if (!locator.failed()) return std::string("invalid JSON: ") + error.what();
  // The token ends at or just before `position` (the parser may have read one character past
  // it); its line and column are those of its first character.
  std::size_t end = std::min(locator.position(), text.size());
  std::size_t start = end;
  if (!locator.token().empty()) {
    const std::size_t found = text.rfind(locator.token(), end);
    if (found != std::string::npos) start = found;
  }
  int line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < start; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  const std::string where =
      "line " + std::to_string(line) + ", column " + std::to_string(start - line_start + 1);
  const std::string at_key = locator.path().empty() ? "" : " (at key '" + locator.path() + "')";
  if (error.id == kNumberOverflowId) {
    return where + ": number " + CutForMessage(locator.token()) + " is out of range of a double" +
           at_key;
  }
  return std::string("invalid JSON: ") + CutForMessage(error.what()) + at_key;
}

std::string CutForMessage(const std::string& text) {
  if (text.size() <= kMaxQuotedCharacters) return text;
  // Not inside a UTF-8 sequence: back up over continuation bytes (10xxxxxx).
  std::size_t cut = kMaxQuotedCharacters;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return text.substr(0, cut) + "... (" + std::to_string(text.size()) + " characters)";
}

}  // namespace triaxcal::calibrate
