#include "server/checker_registry.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace scn::service {

void CheckerRegistry::Register(const std::string& name, const std::string& description,
                               CheckerFactory factory) {
  entries_[name] = Entry{description, std::move(factory)};
}

std::vector<std::string> CheckerRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, entry] : entries_) names.push_back(name);
  return names;
}

std::string CheckerRegistry::Description(const std::string& name) const {
  auto it = entries_.find(name);
  return it == entries_.end() ? std::string() : it->second.description;
}

absl::StatusOr<CreatedChecker> CheckerRegistry::Create(const std::string& name,
                                                       const CheckerOptions& options) const {
  auto it = entries_.find(name);
  if (it == entries_.end())
    return absl::NotFoundError(absl::StrCat(
        "no checker named '", name, "' in this server; built in: ", absl::StrJoin(Names(), ", ")));
  auto created = it->second.factory(options);
  if (!created.ok()) return created.status();
  if (created->checker == nullptr)
    return absl::InternalError(absl::StrCat("checker factory '", name, "' returned nothing"));
  return created;
}

}  // namespace scn::service
