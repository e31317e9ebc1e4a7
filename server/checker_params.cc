#include "server/checker_params.h"

#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/common/key_value.h"
#include "core/common/status.h"

namespace scn::service {
namespace {

bool Takes(const checkers::CheckerInfo& info, const std::string& key) {
  for (const checkers::CheckerParam& p : info.params)
    if (p.name == key) return true;
  return false;
}

std::string KeysTaken(const std::map<std::string, const checkers::CheckerInfo*>& served) {
  std::vector<std::string> parts;
  for (const auto& [name, info] : served) {
    std::vector<std::string> keys;
    for (const checkers::CheckerParam& p : info->params) keys.push_back(p.name);
    parts.push_back(absl::StrCat(name, ": ", keys.empty() ? "none" : absl::StrJoin(keys, ", ")));
  }
  return absl::StrJoin(parts, "; ");
}

}  // namespace

absl::StatusOr<CheckerRequests> ResolveCheckerParams(const ServerConfig& config,
                                                     const checkers::CheckerCatalogue& catalogue) {
  CheckerRequests out;
  out.env.threads = config.checker_threads;
  out.env.workers = config.workers;
  std::map<std::string, const checkers::CheckerInfo*> served;
  for (const std::string& name : config.checkers) {
    SCN_ASSIGN_OR_RETURN(const checkers::CheckerInfo* info, catalogue.Info(name));
    if (info->input == checkers::CheckerInput::kMeshes)
      return absl::InvalidArgumentError(absl::StrCat(
          "checker '", name, "' scores true meshes only; the service takes point clouds"));
    served[name] = info;
    checkers::ParamMap& params = out.params[name];
    if (!config.model_path.empty() && Takes(*info, "model")) params["model"] = config.model_path;
    if (name == "point-distance") {
      params["clearance"] = absl::StrFormat("%.17g", config.pd_clearance);
      params["max_object_points"] = absl::StrCat(config.pd_max_object_points);
    }
  }
  for (const std::string& kv : config.checker_params) {
    auto key_value = SplitKeyValue(kv);
    if (!key_value)
      return absl::InvalidArgumentError(
          absl::StrCat("--checker-param '", kv, "' is not [CHECKER.]KEY=VALUE"));
    std::string key = key_value->first;
    const std::string value = key_value->second;
    // "NAME.KEY": only checker NAME (checker names have no dots; keys neither).
    const size_t dot = key.find('.');
    if (dot != std::string::npos) {
      const std::string name = key.substr(0, dot);
      key = key.substr(dot + 1);
      auto it = served.find(name);
      if (it == served.end())
        return absl::InvalidArgumentError(
            absl::StrCat("--checker-param '", kv, "': checker '", name,
                         "' is not served (--checkers ", absl::StrJoin(config.checkers, ","), ")"));
      if (!Takes(*it->second, key))
        return absl::InvalidArgumentError(absl::StrCat("--checker-param '", kv, "': checker '",
                                                       name, "' has no parameter '", key,
                                                       "'; parameters: ", KeysTaken(served)));
      out.params[name][key] = value;
      continue;
    }
    bool used = false;
    for (const auto& [name, info] : served) {
      if (!Takes(*info, key)) continue;
      out.params[name][key] = value;
      used = true;
    }
    if (!used)
      return absl::InvalidArgumentError(
          absl::StrCat("--checker-param '", kv, "': no served checker has a parameter '", key,
                       "'; parameters: ", KeysTaken(served)));
  }
  return out;
}

}  // namespace scn::service
