// "KEY=VALUE" as the command lines and checker specs take it: the key is
// everything before the first '=' and must not be empty; the value is the
// rest (it may hold '=' itself, or be empty). Callers say what was wrong in
// their own terms.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "absl/strings/string_view.h"

namespace scn {

// (key, value), or nullopt when `kv` has no '=' or nothing before it.
inline std::optional<std::pair<std::string, std::string>> SplitKeyValue(absl::string_view kv) {
  const size_t eq = kv.find('=');
  if (eq == absl::string_view::npos || eq == 0) return std::nullopt;
  return std::pair<std::string, std::string>(std::string(kv.substr(0, eq)),
                                             std::string(kv.substr(eq + 1)));
}

}  // namespace scn
