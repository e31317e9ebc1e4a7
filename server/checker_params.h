// The server's checker flags as catalogue requests (core/checkers): which
// parameters each served checker gets.
//   --model PATH                -> model=PATH for the checkers that take it
//   --pd-clearance, --pd-max-object-points
//                               -> point-distance's clearance, max_object_points
//   --checker-param KEY=VALUE   -> every served checker that takes KEY
//   --checker-param NAME.KEY=VALUE -> checker NAME only
//   --checker-threads, --workers -> the checkers' environment
#pragma once

#include <map>
#include <string>

#include "absl/status/statusor.h"
#include "core/checkers/catalogue.h"
#include "server/config.h"

namespace scn::service {

struct CheckerRequests {
  checkers::CheckerEnvironment env;
  std::map<std::string, checkers::ParamMap> params;  // by served checker name
};

// NotFound for a checker the catalogue does not know (listing those it
// does); InvalidArgument for a checker that needs true meshes (the service
// takes clouds), a --checker-param that is not [NAME.]KEY=VALUE, names a
// checker not served, or sets a key no served checker takes (listing the
// keys each takes). Values are checked when the checkers are created.
absl::StatusOr<CheckerRequests> ResolveCheckerParams(const ServerConfig& config,
                                                     const checkers::CheckerCatalogue& catalogue);

}  // namespace scn::service
