#include "tools/scn/world_flags.h"

#include <nlohmann/json.hpp>

#include "absl/strings/str_split.h"

namespace scn::tools {

void AddWorldFlags(CLI::App* cmd, WorldFlags* f) {
  cmd->add_option("--objects", f->objects_dir,
                  "directory of user meshes (OBJ, STL, PLY, metres) for scene and query objects");
  cmd->add_option("--user-fraction", f->user_fraction,
                  "with --objects: share of objects drawn from user meshes (rest procedural)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--categories", f->categories,
                  "procedural categories, comma-separated (box,cylinder,bowl,mug,bottle,"
                  "superquadric,union,hull); default all");
  cmd->add_option("--min-objects", f->min_objects, "fewest objects per scene")->check(CLI::Range(1, 100));
  cmd->add_option("--max-objects", f->max_objects, "most objects per scene")->check(CLI::Range(1, 100));
  cmd->add_option("--trajectories", f->trajectories, "query trajectories per pair")->check(CLI::Range(1, 4096));
  cmd->add_option("--poses-per-trajectory", f->poses_per_trajectory, "poses per trajectory")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--scene-points", f->scene_points, "points sampled from the scene cloud")
      ->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--object-points", f->object_points, "points sampled from the object cloud")
      ->check(CLI::Range(1, 1 << 16));
  cmd->add_flag("--noise", f->noise, "add depth sensor noise to renders");
  cmd->add_flag("--store-scene-meshes", f->store_scene_meshes,
                "keep the true scene meshes in each pair (for baselines and label checks)");
}

absl::StatusOr<std::shared_ptr<PairGenerator>> MakeGenerator(const WorldFlags& f, uint64_t seed) {
  if (f.min_objects > f.max_objects)
    return absl::InvalidArgumentError("--min-objects must not exceed --max-objects");
  ObjectSourceOptions so;
  so.objects_dir = f.objects_dir;
  so.user_fraction = f.user_fraction;
  if (!f.categories.empty()) {
    for (absl::string_view name : absl::StrSplit(f.categories, ',', absl::SkipEmpty())) {
      auto c = CategoryFromName(std::string(name));
      if (!c.ok()) return c.status();
      so.categories.push_back(*c);
    }
  }
  auto source = ObjectSource::Create(so);
  if (!source.ok()) return source.status();
  PairOptions po;
  po.scene.min_objects = f.min_objects;
  po.scene.max_objects = f.max_objects;
  po.queries.num_trajectories = f.trajectories;
  po.queries.poses_per_trajectory = f.poses_per_trajectory;
  po.scene_points = f.scene_points;
  po.object_points = f.object_points;
  po.depth_noise = f.noise;
  po.keep_scene_meshes = f.store_scene_meshes;
  return std::make_shared<PairGenerator>(std::shared_ptr<const ObjectSource>(*source), po, seed);
}

std::string WorldFlagsJson(const WorldFlags& f) {
  nlohmann::json j;
  j["objects_dir"] = f.objects_dir;
  j["user_fraction"] = f.user_fraction;
  j["categories"] = f.categories;
  j["min_objects"] = f.min_objects;
  j["max_objects"] = f.max_objects;
  j["trajectories"] = f.trajectories;
  j["poses_per_trajectory"] = f.poses_per_trajectory;
  j["scene_points"] = f.scene_points;
  j["object_points"] = f.object_points;
  j["noise"] = f.noise;
  j["store_scene_meshes"] = f.store_scene_meshes;
  return j.dump();
}

}  // namespace scn::tools
