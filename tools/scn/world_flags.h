// Flags shared by every subcommand that builds synthetic pairs.
#pragma once

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "absl/status/statusor.h"
#include "core/world/pair_generator.h"

namespace scn::tools {

struct WorldFlags {
  std::string objects_dir;
  double user_fraction = 1.0;
  std::string categories;  // comma-separated, empty = all
  int min_objects = 10, max_objects = 20;
  int trajectories = 64, poses_per_trajectory = 32;
  int scene_points = 32768, object_points = 1024;
  bool noise = false;
  bool store_scene_meshes = false;
  // The pair mix (PairMix): --mix v1 (the method's pairs) or v2 (the
  // planner's queries too); a share given explicitly (>= 0) overrides it.
  std::string mix = "v1";
  double robot_share = -1, hand_share = -1, full_cloud_share = -1, noise_share = -1,
         robot_camera_share = -1, grasp_share = -1, table_free_share = -1, target_free_share = -1,
         grasp_part_share = -1;
  std::string robot_meshes;  // robot link meshes (default the built-in model)
  double label_clearance = 0;  // m, robot and grasp pairs (PairMix::label_clearance)
  // Table-free grasp pairs labelled without the table (--mix v6 sets it).
  bool table_free_labels_without_table = false;
};

// The shares --mix NAME stands for (before explicit overrides).
struct MixShares {
  double robot = 0, hand = 0.3, full_cloud = 0, noise = 0, robot_camera = 0, grasp = 0,
         table_free = 0, target_free = 0, grasp_part = 0;
  bool table_free_labels_without_table = false;
};
absl::StatusOr<MixShares> ResolveMix(const WorldFlags& flags);

void AddWorldFlags(CLI::App* cmd, WorldFlags* flags);
absl::StatusOr<std::shared_ptr<PairGenerator>> MakeGenerator(const WorldFlags& flags,
                                                             uint64_t seed);
// The generation parameters as JSON (stored in dataset manifests).
std::string WorldFlagsJson(const WorldFlags& flags);

}  // namespace scn::tools
