// Command-line flags with an environment mirror, the one convention of every
// process's config (server/config.h, planner/config.h): the variable is SCN_
// plus the flag's long name in capitals, dashes as underscores
// (--max-batch-poses is SCN_MAX_BATCH_POSES); a flag given on the command
// line wins over the environment. Header-only over CLI11; include it only in
// the .cc files that register flags.
#pragma once

#include <cctype>
#include <string>

#include "CLI/CLI.hpp"

namespace scn {

// "--max-batch-poses" -> "SCN_MAX_BATCH_POSES". `flag` is the first name of
// a CLI11 name list ("--out,--output" -> SCN_OUT).
inline std::string EnvName(const std::string& flag) {
  const std::string first = flag.substr(0, flag.find(','));
  std::string e = "SCN_";
  for (char c : first.substr(2)) e.push_back(c == '-' ? '_' : static_cast<char>(std::toupper(c)));
  return e;
}

// An option with its environment variable, its default shown in --help, and
// the last occurrence winning when given twice.
template <typename T>
CLI::Option* EnvOption(CLI::App* app, const std::string& flag, T& value, const std::string& help) {
  return app->add_option(flag, value, help)
      ->envname(EnvName(flag))
      ->capture_default_str()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
}

// A boolean flag with its environment variable ("--pictures,!--no-pictures"
// style names are fine; the variable takes true/false, 1/0).
inline CLI::Option* EnvFlag(CLI::App* app, const std::string& flag, bool& value,
                            const std::string& help) {
  return app->add_flag(flag, value, help)->envname(EnvName(flag))->capture_default_str();
}

}  // namespace scn
