#include "calibrate/commands/command_line.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {

void DescribeCommand(CLI::App* app, const std::string& summary, const std::string& example) {
  app->description(summary);
  app->footer("example:\n  " + example);
  // The reader CLI11 replaced took the last of a repeated option; scripts may rely on it.
  app->option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  // Wide enough for "--volumetric-strain-positive S" beside its description; its own formatter,
  // as subcommands otherwise share their parent's.
  auto formatter = std::make_shared<CLI::Formatter>();
  formatter->column_width(34);
  app->formatter(formatter);
}

CLI::Validator IntegerIn(long lo, long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long value = std::strtol(text.c_str(), &end, 10);
        if (text.empty() || *end != '\0' || errno != 0 || value < lo || value > hi) {
          return "must be an integer in " + range + ", not '" + text + "'";
        }
        return std::string();
      },
      // No text in the help's type column: each option's description states its range.
      std::string());
}

CLI::Option* AddOutOption(CLI::App* app, std::string* out, const std::string& description) {
  const CLI::Validator not_empty(
      [](std::string& text) { return text.empty() ? std::string("needs a folder") : ""; },
      std::string());
  return app->add_option("--out", *out, description)
      ->required()
      ->type_name("DIR")
      ->check(not_empty);
}

CLI::Option* AddThreadsOption(CLI::App* app, int* threads, const std::string& description) {
  return app->add_option("--threads", *threads, description)
      ->type_name("N")
      ->check(IntegerIn(1, 1024));
}

CLI::Option* AddQuietFlag(CLI::App* app, bool* quiet, const std::string& description) {
  return app->add_flag("--quiet", *quiet, description);
}

CLI::Option* AddRunTimeoutOption(CLI::App* app, double* seconds) {
  return app
      ->add_option("--run-timeout", *seconds,
                   "stop a triaxial run still going after SECONDS and count it as failed\n"
                   "(status timed_out; default: no limit)")
      ->type_name("SECONDS")
      ->check(CLI::PositiveNumber);
}

CLI::Option* AddRepeatedOption(CLI::App* app, const std::string& name,
                               std::vector<std::string>* values, const std::string& description) {
  // One value per occurrence: without it a vector option also takes the arguments after its
  // value (a positional file name after "--map a=b" would become a second mapping).
  return app->add_option(name, *values, description)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

std::string ParseErrorMessage(const std::string& name, const CLI::App& app,
                              const CLI::ParseError& error) {
  std::string text = error.what();
  // CLI11 lists the arguments it could not place last first ("not expected: red --colour"); the
  // first one is the one to name (its value, if any, follows it).
  const std::vector<std::string> left = app.remaining();
  if (dynamic_cast<const CLI::ExtrasError*>(&error) != nullptr && !left.empty()) {
    const bool option = left.front().size() > 1 && left.front()[0] == '-';
    text =
        std::string(option ? "unknown argument '" : "unexpected argument '") + left.front() + "'";
  }
  return text + " (triaxcal " + (name.empty() ? "" : name + " ") + "--help: the options)";
}

int RunCommandLine(const std::string& name, CommandDeclaration declare,
                   const std::vector<std::string>& args) {
  CLI::App app(std::string(), name);
  const CommandAction action = declare(&app);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 parses from the back
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help("triaxcal").c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& error) {
    throw ConfigError(ParseErrorMessage(name, app, error));
  }
  return action();
}

}  // namespace triaxcal::calibrate
