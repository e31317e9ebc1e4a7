#include "tools/scn/world_flags.h"

#include <nlohmann/json.hpp>

#include "absl/strings/str_split.h"
#include "core/planning/robot_query_objects.h"
#include "core/robot/link_geometry.h"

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
  cmd->add_option("--mix", f->mix,
                  "pair mix: v1 (the method's pairs) or v2 (robot links and gripper 25%, "
                  "fully sampled object clouds 25% of object queries, depth noise 30%, robot "
                  "head/wrist cameras 30%) or v3 (v2, and the open gripper at grasps of the "
                  "scene's objects for 20% of the other pairs, half of those without the "
                  "table's points) or v4 (v3 with every grasp pair asking about everything "
                  "but the grasped object, which leaves the scene cloud and the labels) or v5 "
                  "(v4 with grasp pairs 30% of the other pairs, half of them the hand link or "
                  "a finger alone, as the arm check at a grasp asks) or v6 (v5 with the "
                  "table-free grasp pairs labelled without the table, which grasp selection "
                  "tests as a plane)")
      ->check(CLI::IsMember({"v1", "v2", "v3", "v4", "v5", "v6"}));
  auto share = [&](const char* name, double* value, const char* what) {
    cmd->add_option(name, *value, std::string(what) + " (overrides --mix)")
        ->check(CLI::Range(0.0, 1.0));
  };
  share("--robot-share", &f->robot_share,
        "share of pairs whose query is a Panda link or the gripper, cloud over the whole mesh");
  share("--hand-share", &f->hand_share,
        "of robot queries: share that is the hand with fingers at a random opening");
  share("--full-cloud-share", &f->full_cloud_share,
        "of object queries: share with a cloud sampled over the whole surface");
  share("--noise-share", &f->noise_share, "share of pairs rendered with depth noise");
  share("--robot-camera-share", &f->robot_camera_share,
        "share of pairs seen from a robot head/wrist camera pose");
  share("--grasp-share", &f->grasp_share,
        "of pairs that are not robot queries: the open gripper at grasps of the scene's objects");
  share("--table-free-share", &f->table_free_share,
        "of grasp pairs: the scene cloud without the table's points (the planner's gripper check)");
  share("--target-free-share", &f->target_free_share,
        "of grasp pairs: the grasped object out of the scene cloud and the labels (the planner's "
        "gripper check leaves the target out)");
  share("--grasp-part-share", &f->grasp_part_share,
        "of grasp pairs: the hand link or a finger alone at the grasp, with the link cloud of "
        "the engine's configuration queries (the planner's arm check)");
  cmd->add_option("--label-clearance", f->label_clearance,
                  "robot and grasp pairs: a pose nearer than this (m) to the table or an object "
                  "is labelled colliding (default 0: contact)")
      ->check(CLI::Range(0.0, 0.049));
  cmd->add_flag("--table-free-labels-without-table", f->table_free_labels_without_table,
                "table-free grasp pairs: labels without the table too (grasp selection tests the "
                "table as a plane; --mix v6 sets it)");
  cmd->add_option("--robot-meshes", f->robot_meshes,
                  "robot link meshes laid out like franka_description (default: built-in model)");
}

absl::StatusOr<MixShares> ResolveMix(const WorldFlags& f) {
  MixShares m;
  const bool v6 = f.mix == "v6";
  if (f.mix == "v2" || f.mix == "v3" || f.mix == "v4" || f.mix == "v5" || v6) {
    m.robot = 0.25;
    m.full_cloud = 0.25;
    m.noise = 0.3;
    m.robot_camera = 0.3;
  } else if (f.mix != "v1") {
    return absl::InvalidArgumentError("--mix must be v1, v2, v3, v4, v5 or v6, got " + f.mix);
  }
  if (f.mix == "v3" || f.mix == "v4" || f.mix == "v5" || v6) {
    m.grasp = 0.2;
    m.table_free = 0.5;
  }
  if (f.mix == "v4" || f.mix == "v5" || v6) m.target_free = 1.0;
  if (f.mix == "v5" || v6) {
    m.grasp = 0.3;
    m.grasp_part = 0.5;
  }
  m.table_free_labels_without_table = v6 || f.table_free_labels_without_table;
  if (f.grasp_share >= 0) m.grasp = f.grasp_share;
  if (f.table_free_share >= 0) m.table_free = f.table_free_share;
  if (f.target_free_share >= 0) m.target_free = f.target_free_share;
  if (f.grasp_part_share >= 0) m.grasp_part = f.grasp_part_share;
  if (f.robot_share >= 0) m.robot = f.robot_share;
  if (f.hand_share >= 0) m.hand = f.hand_share;
  if (f.full_cloud_share >= 0) m.full_cloud = f.full_cloud_share;
  if (f.noise_share >= 0) m.noise = f.noise_share;
  if (f.robot_camera_share >= 0) m.robot_camera = f.robot_camera_share;
  return m;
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
  auto mix = ResolveMix(f);
  if (!mix.ok()) return mix.status();
  po.mix.robot_share = mix->robot;
  po.mix.full_cloud_share = mix->full_cloud;
  po.mix.noise_share = mix->noise;
  po.mix.robot_camera_share = mix->robot_camera;
  po.mix.grasp_share = mix->grasp;
  po.mix.table_free_share = mix->table_free;
  po.mix.target_free_share = mix->target_free;
  po.mix.label_clearance = f.label_clearance;
  po.mix.table_free_labels_without_table = mix->table_free_labels_without_table;
  if (mix->robot > 0 || mix->grasp > 0) {
    panda::LinkCollisionModel links = panda::LinkCollisionModel::BuiltIn();
    if (!f.robot_meshes.empty()) {
      auto loaded = panda::LinkCollisionModel::LoadMeshDirectory(f.robot_meshes);
      if (!loaded.ok()) return loaded.status();
      links = *std::move(loaded);
    }
    if (mix->grasp > 0) {
      planning::GripperGraspQueryOptions grasp_options;
      grasp_options.part_share = mix->grasp_part;
      auto grasps = planning::GripperGraspQueries::Create(links, grasp_options);
      if (!grasps.ok()) return grasps.status();
      po.mix.grasp_queries = *std::move(grasps);
    }
    auto robot = planning::RobotQueryObjects::Create(std::move(links), mix->hand);
    if (!robot.ok()) return robot.status();
    po.mix.robot_queries = *std::move(robot);
  }
  if (auto st = PairGenerator::ValidateOptions(po); !st.ok()) return st;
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
  // Only a non-v1 mix is recorded, so v1 manifests (and growing them) are
  // unchanged.
  auto mix = ResolveMix(f);
  if (mix.ok() && (mix->robot > 0 || mix->full_cloud > 0 || mix->noise > 0 ||
                   mix->robot_camera > 0 || mix->grasp > 0)) {
    j["mix"] = {{"robot_share", mix->robot},
                {"hand_share", mix->hand},
                {"full_cloud_share", mix->full_cloud},
                {"noise_share", mix->noise},
                {"robot_camera_share", mix->robot_camera},
                {"robot_meshes", f.robot_meshes}};
    if (mix->grasp > 0) {  // absent otherwise, so v2 manifests are unchanged
      j["mix"]["grasp_share"] = mix->grasp;
      j["mix"]["table_free_share"] = mix->table_free;
      // Absent when 0, so v3 manifests are unchanged.
      if (mix->target_free > 0) j["mix"]["target_free_share"] = mix->target_free;
      if (mix->grasp_part > 0) j["mix"]["grasp_part_share"] = mix->grasp_part;  // likewise v4
    }
    if (f.label_clearance > 0) j["mix"]["label_clearance"] = f.label_clearance;  // likewise
    if (mix->table_free_labels_without_table)                                    // likewise v5
      j["mix"]["table_free_labels_without_table"] = true;
  }
  return j.dump();
}

}  // namespace scn::tools
