// Generates scene/object pairs end to end: scene, camera, depth render,
// scene cloud, query object rendered alone, query poses and FCL labels.
// Deterministic in (seed, pair index), independent of thread count.
#pragma once

#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "absl/status/statusor.h"
#include "core/world/camera.h"
#include "core/world/pair.h"
#include "core/world/queries.h"
#include "core/world/query_object.h"
#include "core/world/scene.h"

namespace scn {

// The camera range of a robot's own sensors: a head camera (far, wide
// azimuth) down to a wrist camera close above the table, looking at a point
// jittered over the table instead of its centre.
struct RobotCameraRange {
  CameraPoseRange pose{-0.8, 0.8, 0.5, 1.4, 0.8, 2.2};
  double target_jitter_x = 0.2;  // m, target uniform in +-jitter about the table centre
  double target_jitter_y = 0.3;
};

// Kinds of pair beyond the method's protocol (all shares 0: exactly the
// method's pairs, byte for byte). Each pair draws its kinds from a stream of
// its own seed (Rng::Mix(pair seed, kMixStream)), four uniforms, and the
// grasp kinds two more from a stream of their own, so the shares are
// independent and deterministic, and a mix without grasp pairs gives the
// same pairs as before they existed.
struct PairMix {
  // Query objects from `robot_queries` (robot links, the gripper), with
  // clouds sampled over the whole mesh. Needs robot_queries.
  double robot_share = 0;
  // Of the other queries: a cloud sampled over the object's whole surface
  // (SampleSurfacePoints) instead of one rendered view.
  double full_cloud_share = 0;
  // Scenes (and rendered query objects) with depth noise; PairOptions::
  // depth_noise forces it for every pair.
  double noise_share = 0;
  // Camera drawn from `robot_camera` instead of PairOptions::camera.
  double robot_camera_share = 0;
  // Of the pairs that are not robot queries: the open gripper posed at
  // grasps of the scene's objects (grasp_queries), the check grasp
  // selection makes. Needs grasp_queries.
  double grasp_share = 0;
  // Of the grasp pairs: the scene cloud without the table's points (those
  // below table_point_height), as the planner's gripper check sees it; the
  // labels still count the table.
  double table_free_share = 0;
  // Of the grasp pairs: the planner's own question. Every pose grasps one
  // scene object (drawn uniformly), whose points leave the scene cloud
  // (its pixels cut from the rendered image, shadows and all) and whose
  // contacts leave the labels: the gripper against everything but the
  // object it grasps, as grasp selection asks with the target taken out.
  // Object name "panda-gripper-grasp-<opening>-without-<object index>".
  double target_free_share = 0;
  // Labels of the robot and grasp pairs with a margin: a pose nearer than
  // this (metres) to the table or an object counts as colliding
  // (CollisionScene::WithinClearance). 0: contact, as every other pair.
  double label_clearance = 0;
  // Table-free grasp pairs labelled without the table too. Grasp selection
  // scores the gripper and the arm at a grasp in a scene without the
  // table's points and tests the table itself, as a plane, exactly; labels
  // that count the table teach the model the table from the pose alone (it
  // always lies at z = 0 in M), and grasps near it then fail twice.
  bool table_free_labels_without_table = false;
  double table_point_height = 0.003;  // m above the table top
  std::shared_ptr<const GraspQuerySampler> grasp_queries;
  RobotCameraRange robot_camera;
  std::shared_ptr<const QueryObjectSampler> robot_queries;

  bool any() const {
    return robot_share > 0 || full_cloud_share > 0 || noise_share > 0 || robot_camera_share > 0 ||
           grasp_share > 0;
  }
};

struct PairOptions {
  SceneOptions scene;
  QueryOptions queries;
  CameraPoseRange camera;
  int scene_points = 32768;
  int object_points = 1024;
  bool depth_noise = false;
  DepthNoiseOptions noise;
  bool keep_scene_meshes = false;  // fill PairSample::scene_meshes_M
  PairMix mix;
};

// Everything produced for one pair, including the intermediate images
// (kept for rendering and debugging; datasets store only the PairSample).
struct GeneratedPair {
  PairSample sample;
  DepthImage scene_depth;
  DepthImage object_depth;
  Camera camera;
  // Wall time of each stage, seconds (for the generation benchmark).
  double seconds_scene = 0, seconds_render = 0, seconds_object = 0, seconds_labels = 0;
};

// The scene cloud exactly as the pair generator makes it: the table
// (options.scene's size) and every object of `scene` rendered from `camera`
// (occlusions included), depth noise when options.depth_noise, pixels
// deprojected into the model frame M, cropped to options.scene.volume and
// options.scene_points points drawn with `rng` (with replacement when fewer
// are visible). `depth` (may be null) receives the depth image, `meshes_M`
// (may be null) the object meshes in M in scene order. InternalError when no
// point is left. Deterministic in the state of `rng`.
absl::StatusOr<PointCloud> RenderSceneCloud(const Scene& scene, const Camera& camera,
                                            const PairOptions& options, Rng& rng,
                                            DepthImage* depth = nullptr,
                                            std::vector<TriangleMesh>* meshes_M = nullptr);

class PairGenerator {
 public:
  PairGenerator(std::shared_ptr<const ObjectSource> source, PairOptions options, uint64_t seed);

  // InvalidArgument for shares outside [0, 1] or robot_share > 0 without a
  // sampler; call before generating.
  static absl::Status ValidateOptions(const PairOptions& options);
  // Pair number `index` of this generator's seed; thread-safe.
  absl::StatusOr<GeneratedPair> Generate(uint64_t index) const;
  uint64_t PairSeed(uint64_t index) const;
  const PairOptions& options() const { return options_; }
  const std::shared_ptr<const ObjectSource>& source() const { return source_; }

 private:
  std::shared_ptr<const ObjectSource> source_;
  PairOptions options_;
  uint64_t seed_;
};

// An endless PairSource that generates pairs on `threads` background
// threads (in index order, so the stream is deterministic), with a bounded
// prefetch queue.
class StreamingPairSource : public PairSource {
 public:
  StreamingPairSource(std::shared_ptr<const PairGenerator> generator, int threads,
                      uint64_t first_index = 0, int queue_capacity = 16);
  ~StreamingPairSource() override;

  absl::StatusOr<PairSample> Next() override;
  absl::Status Rewind() override { return absl::OkStatus(); }
  int64_t size() const override { return -1; }

 private:
  void Worker();

  std::shared_ptr<const PairGenerator> generator_;
  const int capacity_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::atomic<uint64_t> next_claim_;
  uint64_t next_emit_;
  std::map<uint64_t, absl::StatusOr<PairSample>> ready_;
  bool stop_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace scn
