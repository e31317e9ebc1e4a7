#include "core/world/pair_generator.h"

#include <chrono>

#include "core/geometry/pose.h"
#include "core/world/renderer.h"

namespace scn {
namespace {

PointCloud CropToVolume(const PointCloud& cloud, const SceneVolume& volume) {
  PointCloud out(cloud.rows(), 3);
  int64_t n = 0;
  for (int64_t i = 0; i < cloud.rows(); ++i) {
    const Vec3 p = cloud.row(i).cast<double>().transpose();
    if (volume.Contains(p)) out.row(n++) = cloud.row(i);
  }
  out.conservativeResize(n, 3);
  return out;
}

constexpr int kMaxObjectRetries = 8;

double Since(std::chrono::steady_clock::time_point& t) {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

}  // namespace

absl::StatusOr<PointCloud> RenderSceneCloud(const Scene& scene, const Camera& camera,
                                            const PairOptions& options, Rng& rng, DepthImage* depth,
                                            std::vector<TriangleMesh>* meshes_M) {
  DepthImage local_depth;
  DepthImage& image = depth != nullptr ? *depth : local_depth;
  // The scene as the camera sees it: table and objects, occlusions included.
  {
    DepthRenderer renderer;
    renderer.AddMesh(MakeTableMesh(options.scene.table_size_x, options.scene.table_size_y));
    for (const SceneObject& o : scene.objects) {
      TriangleMesh mesh_W = TransformMesh(o.X_WO, o.model->mesh_O);
      if (meshes_M != nullptr) meshes_M->push_back(mesh_W);
      renderer.AddMesh(mesh_W);
    }
    image = renderer.Render(camera, 1);
  }
  if (options.depth_noise) AddDepthNoise(&image, options.noise, rng);
  const PointCloud scene_W = CropToVolume(Deproject(image, camera), options.scene.volume);
  if (scene_W.rows() == 0) return absl::InternalError("pair generation: empty scene cloud");
  return SamplePoints(scene_W, options.scene_points, rng);
}

PairGenerator::PairGenerator(std::shared_ptr<const ObjectSource> source, PairOptions options,
                             uint64_t seed)
    : source_(std::move(source)), options_(std::move(options)), seed_(seed) {}

uint64_t PairGenerator::PairSeed(uint64_t index) const { return Rng::Mix(seed_, index); }

absl::StatusOr<GeneratedPair> PairGenerator::Generate(uint64_t index) const {
  GeneratedPair out;
  PairSample& s = out.sample;
  s.pair_index = index;
  s.seed = PairSeed(index);
  Rng rng(s.seed);
  auto clock = std::chrono::steady_clock::now();

  auto scene_or = GenerateScene(*source_, rng, options_.scene);
  if (!scene_or.ok()) return scene_or.status();
  Scene& scene = *scene_or;
  s.num_scene_objects = static_cast<int>(scene.objects.size());
  out.seconds_scene = Since(clock);

  out.camera = SampleCamera(rng, Vec3::Zero(), options_.camera);
  s.X_MC = out.camera.X_WC;

  auto cloud_or = RenderSceneCloud(scene, out.camera, options_, rng, &out.scene_depth,
                                   options_.keep_scene_meshes ? &s.scene_meshes_M : nullptr);
  if (!cloud_or.ok()) return cloud_or.status();
  s.scene_cloud_M = *std::move(cloud_or);
  out.seconds_render = Since(clock);

  // The query object, rendered alone at the table centre from the same camera.
  PointCloud object_W;
  TriangleMesh object_mesh_W;
  for (int attempt = 0; attempt < kMaxObjectRetries && object_W.rows() < 16; ++attempt) {
    auto model_or = source_->Sample(rng);
    if (!model_or.ok()) return model_or.status();
    const ObjectModel& model = **model_or;
    const Pose X_WO = SampleRestingPose(model, 0.0, 0.0, rng);
    object_mesh_W = TransformMesh(X_WO, model.mesh_O);
    DepthRenderer renderer;
    renderer.AddMesh(object_mesh_W);
    out.object_depth = renderer.Render(out.camera, 1);
    if (options_.depth_noise) AddDepthNoise(&out.object_depth, options_.noise, rng);
    object_W = Deproject(out.object_depth, out.camera, 0);
    s.object_category = model.category;
    s.object_name = model.name;
  }
  if (object_W.rows() < 16) return absl::InternalError("pair generation: query object unseen");
  const Eigen::RowVector3f c = object_W.colwise().mean();
  PointCloud object_Q = object_W.rowwise() - c;
  s.object_cloud_Q = SamplePoints(object_Q, options_.object_points, rng);
  Pose X_QW = Pose::Identity();
  X_QW.translation() = -c.transpose().cast<double>();
  s.object_mesh_Q = TransformMesh(X_QW, object_mesh_W);
  out.seconds_object = Since(clock);

  // Queries and their ground-truth labels.
  s.poses = GenerateTrajectoryQueries(options_.scene.volume, options_.queries, rng);
  const auto query = CollisionMesh::Create(s.object_mesh_Q);
  s.labels.resize(s.poses.rows());
  for (int64_t i = 0; i < s.poses.rows(); ++i) {
    s.labels[i] = scene.collision.Collides(*query, PoseFromRow(s.poses, i)) ? 1 : 0;
  }
  out.seconds_labels = Since(clock);
  return out;
}

StreamingPairSource::StreamingPairSource(std::shared_ptr<const PairGenerator> generator,
                                         int threads, uint64_t first_index, int queue_capacity)
    : generator_(std::move(generator)),
      capacity_(std::max(1, queue_capacity)),
      next_claim_(first_index),
      next_emit_(first_index) {
  const int n = std::max(1, threads);
  for (int i = 0; i < n; ++i) workers_.emplace_back([this] { Worker(); });
}

StreamingPairSource::~StreamingPairSource() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& w : workers_) w.join();
}

void StreamingPairSource::Worker() {
  for (;;) {
    uint64_t index;
    {
      std::unique_lock<std::mutex> lock(mu_);
      // Bound the work in flight so memory stays flat.
      cv_.wait(lock, [&] {
        return stop_ || next_claim_.load() < next_emit_ + static_cast<uint64_t>(capacity_);
      });
      if (stop_) return;
      index = next_claim_.fetch_add(1);
    }
    auto pair = generator_->Generate(index);
    absl::StatusOr<PairSample> sample =
        pair.ok() ? absl::StatusOr<PairSample>(std::move(pair->sample)) : pair.status();
    {
      std::lock_guard<std::mutex> lock(mu_);
      ready_.emplace(index, std::move(sample));
    }
    cv_.notify_all();
  }
}

absl::StatusOr<PairSample> StreamingPairSource::Next() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return ready_.count(next_emit_) > 0; });
  auto it = ready_.find(next_emit_);
  absl::StatusOr<PairSample> out = std::move(it->second);
  ready_.erase(it);
  ++next_emit_;
  lock.unlock();
  cv_.notify_all();
  return out;
}

}  // namespace scn
