// A small reader for subcommand arguments: flags, options with values, and positionals, with
// errors that name the subcommand, the argument and what was expected.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace triaxcal::calibrate {

class ArgumentReader {
 public:
  ArgumentReader(std::string command, std::vector<std::string> args)
      : command_(std::move(command)), args_(std::move(args)) {}

  bool More() const { return next_ < args_.size(); }
  // True (and consumes it) if the next argument is `name`.
  bool Flag(const std::string& name);
  // True if the next argument is `name` (its value the argument after it) or `name=value`; the
  // value is then read by Integer()/Number()/Text().
  bool Option(const std::string& name);
  // The options of every long-running command: --out DIR, --threads N (when `threads` is not
  // null), --quiet. True (and consumed, the value stored) if the next argument is one of them.
  bool OutThreadsQuiet(std::string* out, int* threads, bool* quiet);
  long Integer(long lo, long hi);
  double Number();
  std::string Text();
  // True (and consumes it) if the next argument is not an option; its text is in `value`.
  bool Positional(std::string* value);
  [[noreturn]] void Unknown() const;

 private:
  std::string ValueOf();
  std::string command_;
  std::vector<std::string> args_;
  std::size_t next_ = 0;
  std::string option_;
  // The value given as `option=value`, if the current option came so.
  std::optional<std::string> inline_value_;
};

}  // namespace triaxcal::calibrate
