// Checkers by name. The server loads the checkers named on its command line
// through this registry, so the learned model and every baseline are
// selected the same way and users can compare them on the same clouds.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/collision_checker.h"

namespace scn::service {

// Everything a factory may need; each uses what applies to it.
struct CheckerOptions {
  std::string model_path;                     // learned: the model file
  double clearance = 0.01;                    // point-distance: m
  int64_t max_object_points = 1024;           // point-distance: object subsampling
  int threads = 0;                            // engines with their own threads; 0: their default
  int workers = 1;                            // engine calls that may run at once
  std::map<std::string, std::string> params;  // --checker-param key=value, free-form
};

struct CreatedChecker {
  std::unique_ptr<CollisionChecker> checker;
  // Shown in ServerInfo: model file, version, training facts, parameters.
  std::map<std::string, std::string> metadata;
};

using CheckerFactory = std::function<absl::StatusOr<CreatedChecker>(const CheckerOptions&)>;

class CheckerRegistry {
 public:
  // Replaces a factory registered under the same name.
  void Register(const std::string& name, const std::string& description, CheckerFactory factory);
  bool Contains(const std::string& name) const { return entries_.count(name) > 0; }
  std::vector<std::string> Names() const;
  std::string Description(const std::string& name) const;
  // NotFound (listing the known names) for an unknown name; the factory's
  // status otherwise.
  absl::StatusOr<CreatedChecker> Create(const std::string& name,
                                        const CheckerOptions& options) const;

 private:
  struct Entry {
    std::string description;
    CheckerFactory factory;
  };
  std::map<std::string, Entry> entries_;
};

// Registers the checkers compiled into this server: "point-distance"
// always, "learned" when the learned checker is built in.
void RegisterBuiltinCheckers(CheckerRegistry* registry);

}  // namespace scn::service
