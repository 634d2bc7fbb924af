#include "calibrate/commands/arguments.h"

#include <cerrno>
#include <cstdlib>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {

bool ArgumentReader::Flag(const std::string& name) {
  if (!More() || args_[next_] != name) return false;
  ++next_;
  return true;
}

bool ArgumentReader::Option(const std::string& name) {
  if (!More()) return false;
  const std::string& arg = args_[next_];
  inline_value_.reset();
  if (arg.size() > name.size() && arg.compare(0, name.size(), name) == 0 &&
      arg[name.size()] == '=') {
    inline_value_ = arg.substr(name.size() + 1);
  } else if (arg != name) {
    return false;
  }
  option_ = name;
  ++next_;
  return true;
}

bool ArgumentReader::OutThreadsQuiet(std::string* out, int* threads, bool* quiet) {
  if (Flag("--quiet")) {
    *quiet = true;
  } else if (Option("--out")) {
    *out = Text();
  } else if (threads != nullptr && Option("--threads")) {
    *threads = static_cast<int>(Integer(1, 1024));
  } else {
    return false;
  }
  return true;
}

std::string ArgumentReader::ValueOf() {
  if (inline_value_) {
    std::string value = *inline_value_;
    inline_value_.reset();
    return value;
  }
  if (!More()) throw ConfigError(command_ + " " + option_ + ": needs a value");
  return args_[next_++];
}

long ArgumentReader::Integer(long lo, long hi) {
  const std::string text = ValueOf();
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || value < lo || value > hi) {
    throw ConfigError(command_ + " " + option_ + " = " + text + ": must be an integer in [" +
                      std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return value;
}

double ArgumentReader::Number() {
  const std::string text = ValueOf();
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') {
    throw ConfigError(command_ + " " + option_ + " = " + text + ": must be a number");
  }
  return value;
}

std::string ArgumentReader::Text() { return ValueOf(); }

bool ArgumentReader::Positional(std::string* value) {
  if (!More() || (args_[next_].size() > 1 && args_[next_][0] == '-')) return false;
  *value = args_[next_++];
  return true;
}

void ArgumentReader::Unknown() const {
  throw ConfigError(command_ + ": unknown argument '" + args_[next_] + "'");
}

}  // namespace triaxcal::calibrate
