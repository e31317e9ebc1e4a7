#include "core/checkers/catalogue.h"

#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/common/key_value.h"
#include "core/common/status.h"

namespace scn::checkers {

const std::string& CheckerParams::String(const std::string& name) const {
  auto it = values_.find(name);
  SCN_CHECK(it != values_.end());  // factories read only parameters they declare
  return it->second;
}

absl::Status CheckerParams::Bad(const std::string& name, const std::string& expected) const {
  return absl::InvalidArgumentError(absl::StrCat("checker '", checker_, "': parameter ", name,
                                                 "='", String(name), "' must be ", expected));
}

absl::StatusOr<double> CheckerParams::Double(const std::string& name, double lo,
                                             double hi) const {
  double v = 0;
  if (!absl::SimpleAtod(String(name), &v) || !std::isfinite(v) || v < lo || v > hi)
    return Bad(name, absl::StrFormat("a number in [%g, %g]", lo, hi));
  return v;
}

absl::StatusOr<int64_t> CheckerParams::Int(const std::string& name, int64_t lo,
                                           int64_t hi) const {
  int64_t v = 0;
  if (!absl::SimpleAtoi(String(name), &v) || v < lo || v > hi)
    return Bad(name, absl::StrFormat("an integer in [%d, %d]", lo, hi));
  return v;
}

absl::StatusOr<uint64_t> CheckerParams::Uint64(const std::string& name) const {
  uint64_t v = 0;
  const std::string& s = String(name);
  if (s.empty() || s[0] == '-' || !absl::SimpleAtoi(s, &v))
    return Bad(name, "an unsigned 64-bit integer");
  return v;
}

absl::StatusOr<bool> CheckerParams::Bool(const std::string& name) const {
  const std::string v = absl::AsciiStrToLower(String(name));
  if (v == "true" || v == "1" || v == "yes" || v == "on") return true;
  if (v == "false" || v == "0" || v == "no" || v == "off") return false;
  return Bad(name, "true or false");
}

void CheckerCatalogue::Register(CheckerInfo info, CheckerFactory factory) {
  const std::string name = info.name;
  entries_[name] = Entry{std::move(info), std::move(factory)};
}

std::vector<std::string> CheckerCatalogue::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, entry] : entries_) names.push_back(name);
  return names;
}

absl::StatusOr<const CheckerInfo*> CheckerCatalogue::Info(const std::string& name) const {
  auto it = entries_.find(name);
  if (it == entries_.end())
    return absl::NotFoundError(absl::StrCat("no checker named '", name,
                                            "'; known: ", absl::StrJoin(Names(), ", ")));
  return &it->second.info;
}

std::string CheckerCatalogue::Description(const std::string& name) const {
  auto it = entries_.find(name);
  return it == entries_.end() ? std::string() : it->second.info.description;
}

absl::StatusOr<CreatedChecker> CheckerCatalogue::Create(const std::string& name,
                                                        const ParamMap& params,
                                                        const CheckerEnvironment& env) const {
  SCN_ASSIGN_OR_RETURN(const CheckerInfo* info, Info(name));
  ParamMap values;
  for (const CheckerParam& p : info->params) values[p.name] = p.default_value;
  for (const auto& [key, value] : params) {
    if (values.count(key) == 0) {
      std::vector<std::string> known;
      for (const CheckerParam& p : info->params) known.push_back(p.name);
      return absl::InvalidArgumentError(
          absl::StrCat("checker '", name, "' has no parameter '", key, "'; it takes: ",
                       known.empty() ? std::string("none") : absl::StrJoin(known, ", ")));
    }
    values[key] = value;
  }
  const CheckerParams checker_params(name, values);
  auto created = entries_.at(name).factory(checker_params, env);
  if (!created.ok()) return created.status();
  if (created->checker == nullptr)
    return absl::InternalError(absl::StrCat("checker factory '", name, "' returned nothing"));
  for (const auto& [key, value] : values) created->metadata["param." + key] = value;
  if (!info->precisions.empty())
    created->metadata["precisions"] = absl::StrJoin(info->precisions, ",");
  return created;
}

absl::StatusOr<std::pair<std::string, ParamMap>> ParseCheckerSpec(absl::string_view spec) {
  const size_t colon = spec.find(':');
  std::pair<std::string, ParamMap> out;
  out.first = std::string(absl::StripAsciiWhitespace(spec.substr(0, colon)));
  if (out.first.empty())
    return absl::InvalidArgumentError(absl::StrCat("checker spec '", spec, "' names no checker"));
  if (colon == absl::string_view::npos) return out;
  for (absl::string_view kv : absl::StrSplit(spec.substr(colon + 1), ',', absl::SkipEmpty())) {
    auto key_value = SplitKeyValue(kv);
    if (!key_value)
      return absl::InvalidArgumentError(
          absl::StrCat("checker spec '", spec, "': '", kv, "' is not key=value"));
    out.second[key_value->first] = std::move(key_value->second);
  }
  return out;
}

absl::StatusOr<CreatedChecker> CheckerCatalogue::CreateFromSpec(
    absl::string_view spec, const CheckerEnvironment& env) const {
  SCN_ASSIGN_OR_RETURN(auto parsed, ParseCheckerSpec(spec));
  return Create(parsed.first, parsed.second, env);
}

std::string CheckerCatalogue::Help() const {
  std::string out = "Checkers (name: parameters as key=value):\n";
  for (const auto& [name, entry] : entries_) {
    const CheckerInfo& i = entry.info;
    absl::StrAppend(&out, "  ", name, "  [", i.probabilistic ? "probabilistic" : "binary",
                    i.exact ? ", exact" : "", i.robot_links ? ", robot links" : "",
                    i.input == CheckerInput::kMeshes ? ", true meshes only (not served)" : "",
                    i.precisions.empty() ? "" : ", precision ",
                    absl::StrJoin(i.precisions, "|"), "]\n      ", i.description, "\n");
    for (const CheckerParam& p : i.params)
      absl::StrAppend(&out, "      ", p.name, " (default '", p.default_value, "'): ",
                      p.description, "\n");
  }
  return out;
}

const CheckerCatalogue& BuiltinCheckers() {
  static const CheckerCatalogue* catalogue = [] {
    auto* c = new CheckerCatalogue;
    RegisterBuiltinCheckers(c);
    return c;
  }();
  return *catalogue;
}

}  // namespace scn::checkers
