// The checker catalogue: every CollisionChecker of the project by name, in
// the spirit of faiss's index_factory. A name plus key=value parameters
// gives a checker; each entry also says what the checker is (capabilities)
// and which parameters it takes (name, default, description), so that
// command lines (--help), the service's ServerInfo and the benchmarks all
// describe and build checkers the same way. The server, the benchmarks and
// the tools resolve checker names only through a catalogue.
//
// Errors: NotFound for an unknown checker name (the message lists the known
// names); InvalidArgument for a parameter the checker does not take (the
// message lists the ones it takes) or a value that does not parse or is out
// of range (the message names the checker, the parameter, the value and what
// is expected). Nothing throws.
//
// Thread safety: a catalogue is filled once (Register), then only read;
// const methods may be called concurrently.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/engine/collision_checker.h"
#include "core/model/model_config.h"

namespace scn::checkers {

// One parameter a checker takes. Values travel as text.
struct CheckerParam {
  std::string name;
  std::string default_value;
  std::string description;
};

// What a checker scores from.
enum class CheckerInput {
  kClouds,  // scene and object point clouds (what the service uploads)
  kMeshes,  // true meshes only (the ground truth; benchmarks, not the service)
};

struct CheckerInfo {
  std::string name;
  std::string description;
  bool exact = false;           // exact for the geometry it sees
  bool probabilistic = false;   // graded probabilities; false: answers are 0 or 1
  bool robot_links = true;      // robot links encode as objects and score (ScoreLinks)
  CheckerInput input = CheckerInput::kClouds;
  std::vector<std::string> precisions;  // values of its "precision" parameter; empty: none
  std::vector<CheckerParam> params;
};

// Set by the process around the checkers, not per checker.
struct CheckerEnvironment {
  int threads = 0;  // threads per engine call; 0: the checker's default
  int workers = 1;  // engine calls that may run at once
};

using ParamMap = std::map<std::string, std::string>;

// The parameter values one factory call sees: every declared parameter,
// given or defaulted. The typed getters return InvalidArgument naming the
// checker, the parameter, the value and what was expected.
class CheckerParams {
 public:
  CheckerParams(std::string checker, ParamMap values)
      : checker_(std::move(checker)), values_(std::move(values)) {}
  // The value of a declared parameter (aborts for an undeclared one: a bug
  // in the factory, not a user error).
  const std::string& String(const std::string& name) const;
  absl::StatusOr<double> Double(const std::string& name, double lo, double hi) const;
  absl::StatusOr<int64_t> Int(const std::string& name, int64_t lo, int64_t hi) const;
  absl::StatusOr<uint64_t> Uint64(const std::string& name) const;
  // "true"/"false", "1"/"0", "yes"/"no", "on"/"off".
  absl::StatusOr<bool> Bool(const std::string& name) const;
  const ParamMap& values() const { return values_; }

 private:
  absl::Status Bad(const std::string& name, const std::string& expected) const;
  std::string checker_;
  ParamMap values_;
};

struct CreatedChecker {
  std::unique_ptr<CollisionChecker> checker;
  // What a user should see about it (ServerInfo, logs): model file, kernels,
  // "param.<name>" = the value used for every parameter, and "precisions"
  // (comma separated) for checkers with precision options.
  std::map<std::string, std::string> metadata;
};

using CheckerFactory =
    std::function<absl::StatusOr<CreatedChecker>(const CheckerParams&, const CheckerEnvironment&)>;

class CheckerCatalogue {
 public:
  // Adds (or replaces) the entry info.name.
  void Register(CheckerInfo info, CheckerFactory factory);

  bool Contains(const std::string& name) const { return entries_.count(name) > 0; }
  std::vector<std::string> Names() const;  // sorted
  // NotFound (listing the known names) for an unknown name.
  absl::StatusOr<const CheckerInfo*> Info(const std::string& name) const;
  std::string Description(const std::string& name) const;  // "" for an unknown name

  // Builds checker `name` with `params` (undeclared keys are refused;
  // missing ones take their defaults). Errors as at the top of this file,
  // or the factory's own status.
  absl::StatusOr<CreatedChecker> Create(const std::string& name, const ParamMap& params = {},
                                        const CheckerEnvironment& env = {}) const;
  // The same from a spec "name" or "name:key=value,key=value".
  absl::StatusOr<CreatedChecker> CreateFromSpec(absl::string_view spec,
                                                const CheckerEnvironment& env = {}) const;

  // Every checker with its capabilities and parameters, for --help.
  std::string Help() const;

 private:
  struct Entry {
    CheckerInfo info;
    CheckerFactory factory;
  };
  std::map<std::string, Entry> entries_;
};

// Splits "name:key=value,key=value" (InvalidArgument for an empty name, a
// pair without '=' or an empty key).
absl::StatusOr<std::pair<std::string, ParamMap>> ParseCheckerSpec(absl::string_view spec);

// The learned checker on a libtorch device ("learned" with device=cuda,
// cuda:N or torch-cpu). The catalogue links no libtorch, so it asks this
// factory, which a process built with the libtorch checker installs at
// start-up (core/checkers/torch_learned.h), before any catalogue is used.
// Without one, such a device is FailedPrecondition naming the build option.
struct LearnedDeviceRequest {
  std::string model;   // model file
  std::string device;  // libtorch's name: "cuda", "cuda:N", "cpu"
  int64_t max_scene_points = 0;
};
using LearnedDeviceFactory =
    std::function<absl::StatusOr<CreatedChecker>(const LearnedDeviceRequest&,
                                                 const CheckerEnvironment&)>;
void InstallLearnedDeviceFactory(LearnedDeviceFactory factory);

// The metadata every learned checker reports, whatever runs it: model
// source, preset, fingerprint, point budgets, default threshold, and the
// planner threshold when the model carries one.
std::map<std::string, std::string> LearnedModelMetadata(const ModelConfig& config,
                                                        uint32_t fingerprint,
                                                        int64_t scene_point_budget,
                                                        const std::string& source);

// Adds the project's checkers: learned, learned-random, point-distance,
// mc-fcl, mc-fcl-tuned, mc-fcl-fill, mc-sdf-scene, mc-sdf-object and
// ground-truth (true meshes only).
void RegisterBuiltinCheckers(CheckerCatalogue* catalogue);

// A catalogue holding the built-in checkers, made once.
const CheckerCatalogue& BuiltinCheckers();

}  // namespace scn::checkers
