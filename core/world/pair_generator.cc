#include "core/world/pair_generator.h"

#include "absl/strings/str_cat.h"
#include "core/common/stopwatch.h"
#include "core/geometry/mesh_properties.h"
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
// Stream tags of the mix draws and of sampled query objects.
constexpr uint64_t kMixStream = 0x6d69782d76320001ull;
constexpr uint64_t kQueryObjectStream = 0x6d69782d76320002ull;
constexpr uint64_t kGraspStream = 0x6d69782d76330001ull;
constexpr uint64_t kTableFreeStream = 0x6d69782d76330002ull;
constexpr uint64_t kTargetFreeStream = 0x6d69782d76340001ull;

// One pair's kinds, drawn from its own stream.
struct PairKind {
  bool robot = false, full_cloud = false, noise = false, robot_camera = false;
  bool grasp = false, table_free = false, target_free = false;
};

PairKind DrawPairKind(const PairOptions& options, uint64_t pair_seed, Rng* mix_rng) {
  PairKind kind;
  if (!options.mix.any()) {
    kind.noise = options.depth_noise;
    return kind;
  }
  *mix_rng = Rng(Rng::Mix(pair_seed, kMixStream));
  const double u_robot = mix_rng->Uniform(), u_full = mix_rng->Uniform();
  const double u_noise = mix_rng->Uniform(), u_camera = mix_rng->Uniform();
  // The grasp draws have a stream of their own: mix_rng goes on to draw
  // the robot camera, and v2 pairs must stay what they were.
  Rng grasp_rng(Rng::Mix(pair_seed, kGraspStream));
  const double u_grasp = grasp_rng.Uniform(), u_table = grasp_rng.Uniform();
  kind.robot = u_robot < options.mix.robot_share;
  kind.grasp = !kind.robot && u_grasp < options.mix.grasp_share;
  kind.table_free = kind.grasp && u_table < options.mix.table_free_share;
  // A stream of its own again, so v3 pairs stay what they were.
  if (kind.grasp && options.mix.target_free_share > 0) {
    Rng target_rng(Rng::Mix(pair_seed, kTargetFreeStream));
    kind.target_free = target_rng.Uniform() < options.mix.target_free_share;
  }
  kind.full_cloud = !kind.robot && !kind.grasp && u_full < options.mix.full_cloud_share;
  kind.noise = options.depth_noise || u_noise < options.mix.noise_share;
  kind.robot_camera = u_camera < options.mix.robot_camera_share;
  return kind;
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

absl::Status PairGenerator::ValidateOptions(const PairOptions& options) {
  const PairMix& m = options.mix;
  for (double share : {m.robot_share, m.full_cloud_share, m.noise_share, m.robot_camera_share,
                       m.grasp_share, m.table_free_share, m.target_free_share}) {
    if (!(share >= 0.0 && share <= 1.0))
      return absl::InvalidArgumentError(absl::StrCat("pair mix: share ", share, " outside [0, 1]"));
  }
  if (m.robot_share > 0 && !m.robot_queries)
    return absl::InvalidArgumentError("pair mix: robot_share > 0 needs a robot query sampler");
  if (m.grasp_share > 0 && !m.grasp_queries)
    return absl::InvalidArgumentError("pair mix: grasp_share > 0 needs a grasp query sampler");
  if (!(m.label_clearance >= 0 && m.label_clearance < 0.05))
    return absl::InvalidArgumentError("pair mix: label_clearance must lie in [0, 0.05) m");
  if (!(m.table_point_height >= 0 && m.table_point_height < 0.05))
    return absl::InvalidArgumentError("pair mix: table_point_height must lie in [0, 0.05) m");
  return absl::OkStatus();
}

uint64_t PairGenerator::PairSeed(uint64_t index) const { return Rng::Mix(seed_, index); }

absl::StatusOr<GeneratedPair> PairGenerator::Generate(uint64_t index) const {
  GeneratedPair out;
  PairSample& s = out.sample;
  s.pair_index = index;
  s.seed = PairSeed(index);
  Rng rng(s.seed);
  Stopwatch clock;

  auto scene_or = GenerateScene(*source_, rng, options_.scene);
  if (!scene_or.ok()) return scene_or.status();
  Scene& scene = *scene_or;
  s.num_scene_objects = static_cast<int>(scene.objects.size());
  out.seconds_scene = clock.LapSeconds();

  Rng mix_rng;
  const PairKind kind = DrawPairKind(options_, s.seed, &mix_rng);
  if (kind.robot_camera) {
    const RobotCameraRange& range = options_.mix.robot_camera;
    const Vec3 target_W(mix_rng.Uniform(-range.target_jitter_x, range.target_jitter_x),
                        mix_rng.Uniform(-range.target_jitter_y, range.target_jitter_y), 0.0);
    out.camera = SampleCamera(mix_rng, target_W, range.pose);
  } else {
    out.camera = SampleCamera(rng, Vec3::Zero(), options_.camera);
  }
  s.X_MC = out.camera.X_WC;

  PairOptions render_options = options_;
  render_options.depth_noise = kind.noise;
  auto cloud_or = RenderSceneCloud(scene, out.camera, render_options, rng, &out.scene_depth,
                                   options_.keep_scene_meshes ? &s.scene_meshes_M : nullptr);
  if (!cloud_or.ok()) return cloud_or.status();
  s.scene_cloud_M = *std::move(cloud_or);
  if (kind.table_free) {
    // The planner's gripper check: the scene less the table's points,
    // drawn back up to scene_points from what is left.
    const PointCloud above = PointsAboveTable(s.scene_cloud_M, options_.mix.table_point_height);
    Rng table_rng(Rng::Mix(s.seed, kTableFreeStream));
    if (above.rows() > 0) s.scene_cloud_M = SamplePoints(above, options_.scene_points, table_rng);
  }
  out.seconds_render = clock.LapSeconds();

  PoseArray posed;       // the grasp pair's own queries, when it has them
  int skip_object = -1;  // the grasped object of a target-free pair
  if (kind.grasp) {
    // The open gripper where grasp selection asks about it.
    int only_object = -1;
    Rng target_rng(Rng::Mix(s.seed, kTargetFreeStream + 1));
    if (kind.target_free && !scene.objects.empty()) {
      only_object = static_cast<int>(
          target_rng.UniformInt(0, static_cast<int64_t>(scene.objects.size()) - 1));
    }
    auto q = options_.mix.grasp_queries->Sample(
        scene, Rng::Mix(s.seed, kQueryObjectStream), options_.object_points,
        options_.queries.num_trajectories * options_.queries.poses_per_trajectory, only_object);
    if (!q.ok()) return q.status();
    if (only_object >= 0 && q->poses_MQ.rows() > 0) {
      // The target's pixels (segment 0 is the table, objects follow in
      // scene order) out of the image, then the cloud made again as above.
      DepthImage cut = out.scene_depth;
      for (size_t px = 0; px < cut.depth.size(); ++px) {
        if (cut.segment[px] == only_object + 1) cut.depth[px] = 0;
      }
      PointCloud rest = CropToVolume(Deproject(cut, out.camera), options_.scene.volume);
      if (kind.table_free) rest = PointsAboveTable(rest, options_.mix.table_point_height);
      if (rest.rows() > 0) {
        s.scene_cloud_M = SamplePoints(rest, options_.scene_points, target_rng);
        skip_object = only_object;
        q->object.name += absl::StrCat("-without-", only_object);
      }
    }
    s.object_cloud_Q = std::move(q->object.cloud_Q);
    s.object_mesh_Q = std::move(q->object.mesh_Q);
    s.object_category = q->object.category;
    s.object_name = std::move(q->object.name);
    posed = std::move(q->poses_MQ);
  } else if (kind.robot) {
    // A robot link or the gripper, its cloud sampled over the whole mesh.
    auto q = options_.mix.robot_queries->Sample(Rng::Mix(s.seed, kQueryObjectStream),
                                                options_.object_points);
    if (!q.ok()) return q.status();
    s.object_cloud_Q = std::move(q->cloud_Q);
    s.object_mesh_Q = std::move(q->mesh_Q);
    s.object_category = q->category;
    s.object_name = std::move(q->name);
  } else if (kind.full_cloud) {
    // An object the robot knows whole (e.g. from its grasp): surface samples.
    auto model_or = source_->Sample(rng);
    if (!model_or.ok()) return model_or.status();
    const ObjectModel& model = **model_or;
    const Pose X_WO = SampleRestingPose(model, 0.0, 0.0, rng);
    const TriangleMesh mesh_W = TransformMesh(X_WO, model.mesh_O);
    const PointCloud cloud_W = SampleSurfacePoints(
        mesh_W, options_.object_points, Rng::Mix(s.seed, kQueryObjectStream));
    if (cloud_W.rows() == 0) return absl::InternalError("pair generation: empty query mesh");
    QueryObject q = CentreOnCloud(cloud_W, mesh_W, model.category, model.name);
    s.object_cloud_Q = std::move(q.cloud_Q);
    s.object_mesh_Q = std::move(q.mesh_Q);
    s.object_category = q.category;
    s.object_name = std::move(q.name);
  } else {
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
      if (kind.noise) AddDepthNoise(&out.object_depth, options_.noise, rng);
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
  }
  out.seconds_object = clock.LapSeconds();

  // Queries and their ground-truth labels.
  s.poses = posed.rows() > 0 ? std::move(posed)
                            : GenerateTrajectoryQueries(options_.scene.volume, options_.queries, rng);
  const auto query = CollisionMesh::Create(s.object_mesh_Q);
  const double clearance = kind.robot || kind.grasp ? options_.mix.label_clearance : 0.0;
  const bool with_table = !(kind.table_free && options_.mix.table_free_labels_without_table);
  s.labels.resize(s.poses.rows());
  for (int64_t i = 0; i < s.poses.rows(); ++i) {
    const Pose X = PoseFromRow(s.poses, i);
    s.labels[i] =
        scene.collision.WithinClearance(*query, X, clearance, skip_object, with_table) ? 1 : 0;
  }
  out.seconds_labels = clock.LapSeconds();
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
