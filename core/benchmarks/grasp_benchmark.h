// The grasp benchmark (the paper's Table II protocol): table-top scenes of 7
// to 10 objects of one category; Franka grasps from the antipodal sampler on
// each object's true mesh, free of that object alone as a grasp planner's
// would be (grasp_sampler.h; checked with the label gripper); by default
// grasps approaching from below the horizontal or with a contact on the
// face the object rests on are dropped and counted; each grasp is labelled
// by FCL with the gripper mesh against the whole scene (table and every
// object, the grasped one included) at the grasp and at a pre-grasp backed
// off along the approach axis. Every checker then scores the same poses
// from the rendered scene cloud and a gripper cloud, and is measured by
// accuracy, precision and recall (positive = collision) at its default
// threshold and by time per grasp.
//
// Frames: the scene's world frame is the checkers' model frame M (table top
// at z = 0, centred at the origin); the gripper cloud and mesh are in the
// hand frame H (see gripper.h), so a checker's object frame is H and its
// poses are hand poses X_MH. Units: metres and seconds.
//
// Poses whose gripper-cloud centroid leaves any checker's volume (flagged
// out_of_volume by a checker, or outside a checker's capabilities().volume_M)
// are excluded from every checker's metrics and counted instead, so all
// checkers are compared on the same poses.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/collision_checker.h"
#include "core/planning/grasp_sampler.h"
#include "core/robot/panda_model.h"
#include "core/world/pair_generator.h"
#include "core/world/shapes.h"

namespace scn::benchmarks {

struct GraspBenchmarkOptions {
  int scenes = 8;
  uint64_t seed = 0;
  // Scene i holds objects of categories[i % size] only (procedural ones).
  std::vector<ShapeCategory> categories = {ShapeCategory::kMug, ShapeCategory::kCylinder,
                                           ShapeCategory::kBox, ShapeCategory::kBowl};
  int min_objects = 7, max_objects = 10;  // per scene
  int grasps_per_object = 10;             // wanted; thin-walled or wide objects may give fewer
  double pregrasp_offset = 0.05;          // m back along the approach axis (hand -z)
  // Grasps whose approach axis (hand +z) is more than this angle (degrees)
  // from straight down (world -z) are dropped before labelling and counted:
  // kept when approach_z <= -cos(angle) in M. The default 90 keeps every
  // approach from the horizontal or above (a gripper cannot come from under
  // the table); 180 keeps every grasp.
  double max_approach_angle_deg = 90;
  // Grasps with a contact less than this height (m) above the table top are
  // dropped and counted: a finger cannot press on the face an object rests
  // on (the sampler sees the mesh alone, so it offers such pairs). Negative
  // keeps them.
  double min_contact_height = 0.001;
  int threads = 1;                              // grasp sampling and FCL labelling; 0 = all cores
  double gripper_opening = panda::kMaxOpening;  // m, for labels and the gripper cloud
  int gripper_points = 1024;                    // points in the gripper cloud given to checkers
  // As the planner's grasp selection scores the gripper: against the scene
  // cloud without the table's points (those below table_point_height), with
  // the table tested exactly instead (a pose collides with it when a
  // gripper-cloud point lies below the table top). Labels are unchanged.
  bool table_as_plane = false;
  double table_point_height = 0.003;  // m above the table top
  std::string robot_meshes_dir;                 // empty: built-in hand and finger shapes
  // Sampler settings; num_grasps is replaced by grasps_per_object. The
  // sampler's object-alone check uses the label gripper (gripper_opening).
  planning::AntipodalSamplerOptions sampler;
  // Table, scene volume, camera range, scene points and depth noise, used
  // exactly as the pair generator uses them; the object counts in
  // render.scene are replaced by min_objects / max_objects.
  PairOptions render;
};

// Binary outcomes, positive = collision.
struct Confusion {
  int64_t tp = 0, fp = 0, tn = 0, fn = 0;

  void Add(bool predicted, bool actual);
  Confusion& operator+=(const Confusion& other);
  int64_t total() const { return tp + fp + tn + fn; }
  // NaN where undefined (no poses, no predicted or no actual positives).
  double accuracy() const;
  double precision() const;
  double recall() const;
};

struct CheckerGraspMetrics {
  std::string name;                   // as given by the caller
  double threshold = 0.5;             // capabilities().default_threshold
  Confusion grasp;                    // poses at the grasp
  Confusion pregrasp;                 // poses at the pre-grasp
  Confusion all() const;              // both
  int64_t flagged_out_of_volume = 0;  // poses this checker flagged itself
  // Per scene with grasps: (scene encoding + gripper encoding + scoring of
  // both poses of every grasp) / grasps in the scene.
  std::vector<double> scene_seconds_per_grasp;
  double seconds_per_grasp_mean = 0, seconds_per_grasp_std = 0;  // across scenes
};

struct GraspSceneSummary {
  int index = 0;
  uint64_t seed = 0;
  ShapeCategory category = ShapeCategory::kBox;
  int objects = 0;
  int64_t grasps = 0;            // sampled in the scene and kept
  int64_t dropped_approach = 0;  // sampled, dropped by max_approach_angle_deg
  int64_t dropped_contact = 0;   // sampled, dropped by min_contact_height
  int64_t grasp_collisions = 0;  // FCL labels over all sampled grasps
  int64_t pregrasp_collisions = 0;
  // Of those, the ones that touch the table (maybe objects too).
  int64_t grasp_table_collisions = 0, pregrasp_table_collisions = 0;
  int64_t excluded_poses = 0;  // grasp and pre-grasp poses out of volume
  int64_t scene_points = 0;
  double seconds_sampling = 0, seconds_labelling = 0;
};

// Totals over the scenes of one category.
struct GraspCategorySummary {
  ShapeCategory category = ShapeCategory::kBox;
  int scenes = 0, objects = 0;
  int64_t grasps = 0, dropped_approach = 0, dropped_contact = 0;
  int64_t grasp_collisions = 0, pregrasp_collisions = 0;              // FCL, over all kept grasps
  int64_t grasp_table_collisions = 0, pregrasp_table_collisions = 0;  // of those, the table's
};

struct GraspBenchmarkResult {
  GraspBenchmarkOptions options;
  std::vector<GraspSceneSummary> scenes;
  std::vector<GraspCategorySummary> categories;  // in options.categories order, no repeats
  int64_t objects = 0;
  int64_t grasps = 0;            // sampled and kept (each gives a grasp and a pre-grasp pose)
  int64_t dropped_approach = 0;  // dropped by max_approach_angle_deg
  int64_t dropped_contact = 0;   // dropped by min_contact_height
  // FCL collisions over all sampled grasps.
  int64_t grasp_collisions = 0, pregrasp_collisions = 0;
  int64_t grasp_table_collisions = 0, pregrasp_table_collisions = 0;  // of those, the table's
  // Poses excluded from the metrics (out of some checker's volume), and the
  // poses and collisions that remain.
  int64_t excluded_grasps = 0, excluded_pregrasps = 0;
  int64_t included_grasps = 0, included_pregrasps = 0;
  int64_t included_grasp_collisions = 0, included_pregrasp_collisions = 0;
  double seconds_sampling = 0;   // antipodal sampling, all scenes (wall)
  double seconds_labelling = 0;  // FCL labels, all scenes (wall)
  int labelling_threads = 1;
  Vec3 gripper_centroid_H = Vec3::Zero();     // of the gripper cloud
  std::vector<CheckerGraspMetrics> checkers;  // in the caller's order
};

// Runs the benchmark. `checkers` pairs a display name with a checker (not
// owned, must outlive the call); none may be null. Deterministic in the
// options apart from timings. InvalidArgument for bad options (scenes < 1,
// no or non-procedural categories, object counts outside 1 <= min <= max,
// grasps_per_object < 1, negative or non-finite pre-grasp offset,
// max_approach_angle_deg outside [0, 180], a NaN min_contact_height,
// threads < 0, gripper_points < 1,
// a null checker or an empty name); a checker's or the
// world's error is returned with the scene and checker named.
absl::StatusOr<GraspBenchmarkResult> RunGraspBenchmark(
    const GraspBenchmarkOptions& options,
    const std::vector<std::pair<std::string, const CollisionChecker*>>& checkers);

// The results as a markdown table (one row per checker: accuracy, precision
// and recall over both poses, at the grasp and at the pre-grasp, and ms per
// grasp) preceded by a line of totals and followed by the FCL collision
// fractions per category.
std::string GraspBenchmarkMarkdown(const GraspBenchmarkResult& result);
// The results as pretty-printed JSON (options, totals, per scene, per
// checker; undefined ratios are null).
std::string GraspBenchmarkJson(const GraspBenchmarkResult& result);
// Writes the JSON and / or the markdown to files (an empty path skips one);
// PermissionDenied naming the path when a file cannot be written.
absl::Status WriteGraspBenchmarkFiles(const GraspBenchmarkResult& result,
                                      const std::string& json_path,
                                      const std::string& markdown_path);

}  // namespace scn::benchmarks
