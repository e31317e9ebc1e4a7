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
#include "core/world/scene.h"

namespace scn {

struct PairOptions {
  SceneOptions scene;
  QueryOptions queries;
  CameraPoseRange camera;
  int scene_points = 32768;
  int object_points = 1024;
  bool depth_noise = false;
  DepthNoiseOptions noise;
  bool keep_scene_meshes = false;  // fill PairSample::scene_meshes_M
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
