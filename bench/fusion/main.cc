// scn_bench_fusion: what a wrist look adds to the external view. For each
// object (a box, a cylinder and procedural objects), alone on the
// simulated workcell's table, the external camera's frame and the wrist
// camera's frame at the planner's first viewpoint (core/planning/
// viewpoints.h) are rendered with the arm at that viewpoint; then
//   single view: the external cloud, robot removed, in the object's box
//                and above the table;
//   fused:       both frames in one TSDF (tsdf_fusion.h), the target out of
//                it (fused_target.h);
// each scored against the true mesh: |distance| of the points to the
// surface (median, 95%), and coverage, the share of the true surface above
// the table (area-uniform samples) with a point within 5 mm. Times: the
// integration of one view and the extraction, median over objects.
// --dump writes the frames (the robot's pixels zeroed), the mesh and the
// samples for scripts/open3d_tsdf_compare.sh; --png draws the fused cloud
// beside the single view for one object. The single view's hidden side is
// also scored, the hull completion (shape_completion.h) against the half
// turn (mirror_completion.h); --png-completion draws the two.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "core/common/png_writer.h"
#include "core/common/random.h"
#include "core/geometry/mesh_properties.h"
#include "core/geometry/pose.h"
#include "core/perception/clustering.h"
#include "core/perception/depth_to_cloud.h"
#include "core/perception/fused_target.h"
#include "core/perception/mirror_completion.h"
#include "core/perception/normals.h"
#include "core/perception/robot_filter.h"
#include "core/perception/shape_completion.h"
#include "core/perception/tsdf_fusion.h"
#include "core/planning/viewpoints.h"
#include "core/sim/capture_frame.h"
#include "core/sim/workcell.h"
#include "core/world/collision.h"
#include "core/world/label_check.h"
#include "core/world/shapes.h"

namespace scn {
namespace {

struct Args {
  int procedural = 6;  // procedural objects after the box and the cylinder
  uint64_t seed = 1;
  double voxel_m = 0.003, truncation_m = 0.012;
  double coverage_m = 0.005;
  bool noise = false;
  std::string dump, png, png_completion, score_open3d;
  int picture = 2;  // object index drawn by --png
};

struct Score {
  double median_mm = 0, p95_mm = 0, coverage = 0;
  int64_t points = 0;
};

const panda::LinkCollisionModel& Links() {
  static const auto* links = new panda::LinkCollisionModel(panda::LinkCollisionModel::BuiltIn());
  return *links;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[size_t(q * double(v.size() - 1))];
}

// The distance from p to the mesh, and the nearest triangle (its index).
double MeshDistance(const TriangleMesh& mesh_B, const Vec3& p, int64_t* nearest = nullptr) {
  double best = 1e9;
  for (int64_t t = 0; t < mesh_B.num_faces(); ++t) {
    const double d = PointTriangleDistance(p, mesh_B.vertices.row(mesh_B.faces(t, 0)).transpose(),
                                           mesh_B.vertices.row(mesh_B.faces(t, 1)).transpose(),
                                           mesh_B.vertices.row(mesh_B.faces(t, 2)).transpose());
    if (d < best) {
      best = d;
      if (nearest != nullptr) *nearest = t;
    }
  }
  return best;
}

Vec3 TriangleNormal(const TriangleMesh& mesh_B, int64_t t) {
  const Vec3 a = mesh_B.vertices.row(mesh_B.faces(t, 0)).transpose();
  const Vec3 b = mesh_B.vertices.row(mesh_B.faces(t, 1)).transpose();
  const Vec3 c = mesh_B.vertices.row(mesh_B.faces(t, 2)).transpose();
  return (b - a).cross(c - a).normalized();
}

// An inferred surface against the true mesh: |distance| (95%) and the
// angle of its normals to the nearest triangle's (median) over its points
// above the table; coverage of the hidden surface, the samples with no
// measured point within coverage_m, by an inferred point within it.
struct InferredScore {
  double p95_mm = NAN, normal_deg = NAN, hidden_coverage = NAN;
  int64_t points = 0;
};
InferredScore ScoreInferred(const PointCloud& inferred_B, const PointCloud& normals_B,
                            const PointCloud& measured_B, const TriangleMesh& mesh_B,
                            const std::vector<Vec3>& samples, double coverage_m, double table_z) {
  InferredScore s;
  std::vector<double> d, angle;
  for (int64_t i = 0; i < inferred_B.rows(); ++i) {
    const Vec3 p = inferred_B.row(i).transpose().cast<double>();
    if (p.z() < table_z + 0.006) continue;  // the bottom: no grasp meets it
    int64_t t = 0;
    d.push_back(MeshDistance(mesh_B, p, &t));
    const Vec3 n = normals_B.row(i).transpose().cast<double>().normalized();
    angle.push_back(std::acos(std::clamp(n.dot(TriangleNormal(mesh_B, t)), -1.0, 1.0)) * 180 /
                    M_PI);
  }
  s.points = int64_t(d.size());
  s.p95_mm = 1e3 * Quantile(d, 0.95);
  s.normal_deg = Quantile(angle, 0.5);
  auto near = [&](const PointCloud& cloud, const Vec3& q) {
    for (int64_t i = 0; i < cloud.rows(); ++i)
      if ((cloud.row(i).transpose().cast<double>() - q).squaredNorm() < coverage_m * coverage_m)
        return true;
    return false;
  };
  int64_t hidden = 0, covered = 0;
  for (const Vec3& q : samples) {
    if (near(measured_B, q)) continue;
    ++hidden;
    covered += near(inferred_B, q) ? 1 : 0;
  }
  s.hidden_coverage = hidden > 0 ? double(covered) / double(hidden) : NAN;
  return s;
}

// Area-uniform samples of the mesh above min_z (B's z is up).
std::vector<Vec3> SampleSurface(const TriangleMesh& mesh_B, int n, double min_z, uint64_t seed) {
  const PointCloud all = SampleSurfacePoints(mesh_B, 2 * n, seed);
  std::vector<Vec3> out;
  for (int64_t i = 0; i < all.rows() && int(out.size()) < n; ++i) {
    const Vec3 p = all.row(i).transpose().cast<double>();
    if (p.z() > min_z) out.push_back(p);
  }
  return out;
}

// The rows of cloud_B above the table and inside the box.
PointCloud InBoxAboveTable(const PointCloud& cloud_B, const Aabb& box_B, double table_z) {
  std::vector<int32_t> rows;
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    const Vec3 p = cloud_B.row(i).transpose().cast<double>();
    if (p.z() > table_z + 0.006 && (p.array() >= box_B.min.array()).all() &&
        (p.array() <= box_B.max.array()).all())
      rows.push_back(int32_t(i));
  }
  return perception::SelectRows(cloud_B, rows);
}

Score ScoreCloud(const PointCloud& cloud_B, const TriangleMesh& mesh_B,
                 const std::vector<Vec3>& samples, double coverage_m) {
  Score s;
  s.points = cloud_B.rows();
  std::vector<double> d;
  for (int64_t i = 0; i < cloud_B.rows(); ++i)
    d.push_back(MeshDistance(mesh_B, cloud_B.row(i).transpose().cast<double>()));
  s.median_mm = 1e3 * Quantile(d, 0.5);
  s.p95_mm = 1e3 * Quantile(d, 0.95);
  int64_t covered = 0;
  for (const Vec3& q : samples) {
    bool near = false;
    for (int64_t i = 0; i < cloud_B.rows() && !near; ++i)
      near =
          (cloud_B.row(i).transpose().cast<double>() - q).squaredNorm() < coverage_m * coverage_m;
    covered += near ? 1 : 0;
  }
  s.coverage = samples.empty() ? 0 : double(covered) / double(samples.size());
  return s;
}

// Splats of `layers` (points, normals, colour) seen from X_BC, Lambert-shaded.
struct Splats {
  const PointCloud* points_B;
  const PointCloud* normals_B;
  std::vector<std::array<uint8_t, 3>> colors;  // per point
};
void DrawPanel(const std::vector<Splats>& layers, const Pose& X_BC, const CameraIntrinsics& k,
               int x0, RgbImage* img) {
  std::vector<float> zbuf(size_t(k.width) * k.height, 1e9f);
  const Pose X_CB = X_BC.inverse();
  const Vec3 light_C = Vec3(0.3, -0.5, -1).normalized();  // toward the light: behind the eye, up
  for (const Splats& l : layers) {
    for (int64_t i = 0; i < l.points_B->rows(); ++i) {
      const Vec3 p = X_CB * l.points_B->row(i).transpose().cast<double>();
      if (p.z() <= 0.05) continue;
      const Vec3 n = X_CB.linear() * l.normals_B->row(i).transpose().cast<double>();
      const double shade = 0.45 + 0.55 * std::max(0.0, n.dot(light_C));
      const int u = int(std::lround(k.fx * p.x() / p.z() + k.cx));
      const int v = int(std::lround(k.fy * p.y() / p.z() + k.cy));
      for (int dv = -2; dv <= 2; ++dv)
        for (int du = -2; du <= 2; ++du) {
          if (du * du + dv * dv > 5) continue;
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= k.width || vv >= k.height) continue;
          float& z = zbuf[size_t(vv) * k.width + uu];
          if (p.z() >= z) continue;
          z = float(p.z());
          const auto& c = l.colors[size_t(i)];
          img->Set(x0 + uu, vv, uint8_t(c[0] * shade), uint8_t(c[1] * shade),
                   uint8_t(c[2] * shade));
        }
    }
  }
}

constexpr std::array<uint8_t, 3> kOrange{235, 140, 40}, kGrey{170, 170, 170}, kBlue{60, 110, 220},
    kGreen{40, 170, 90}, kPurple{150, 70, 190};

// The pictures' camera: across the external camera's line of sight, so
// that its unseen side shows.
CameraIntrinsics SideIntrinsics() {
  CameraIntrinsics k;
  k.width = 480;
  k.height = 400;
  k.fx = k.fy = 900;
  k.cx = 240;
  k.cy = 200;
  return k;
}
Pose SideCamera_B(const Vec3& centroid_B, const Vec3& camera_B) {
  planning::ViewpointOptions side;
  side.distance_m = 0.55;
  side.elevation_rad = 0.5;
  side.spread_rad = 1.6;
  return planning::ViewpointCamera_B(centroid_B, camera_B, 1, side);
}

// Two panels of k's size side by side, a black line between them.
bool WritePanels(const std::string& path, const CameraIntrinsics& k, RgbImage* img) {
  for (int v = 0; v < k.height; ++v) img->Set(k.width, v, 0, 0, 0);
  if (auto st = WritePng(path, *img); !st.ok()) {
    std::fprintf(stderr, "error: %s\n", st.ToString().c_str());
    return false;
  }
  return true;
}

void WriteDump(const std::string& dir, int index, const perception::DepthFrame& external,
               const perception::DepthFrame& wrist, const TriangleMesh& mesh_B,
               const std::vector<Vec3>& samples, const perception::TsdfOptions& o, double table_z,
               const std::string& name) {
  const std::string d = dir + "/object_" + std::to_string(index);
  std::filesystem::create_directories(d);
  std::ofstream(d + "/name.txt") << name << "\n";
  std::ofstream views(d + "/views.txt");
  int v = 0;
  for (const perception::DepthFrame* f : {&external, &wrist}) {
    // Open3D takes no pixel mask: the robot's pixels are zeroed (no return).
    std::vector<float> depth = f->depth_m;
    auto mask = perception::RobotPixelMask(*f, Links());
    if (mask.ok())
      for (size_t p = 0; p < depth.size(); ++p) depth[p] = (*mask)[p] ? 0.0f : depth[p];
    std::ofstream(d + "/view_" + std::to_string(v) + ".f32", std::ios::binary)
        .write(reinterpret_cast<const char*>(depth.data()), std::streamsize(4 * depth.size()));
    const CameraIntrinsics& k = f->intrinsics;
    views << k.width << " " << k.height << " " << k.fx << " " << k.fy << " " << k.cx << " " << k.cy;
    const Eigen::Matrix4d T = f->X_BC.matrix();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) views << " " << T(r, c);
    views << "\n";
    ++v;
  }
  std::ofstream mesh(d + "/mesh.obj");
  for (int64_t i = 0; i < mesh_B.num_vertices(); ++i)
    mesh << "v " << mesh_B.vertices(i, 0) << " " << mesh_B.vertices(i, 1) << " "
         << mesh_B.vertices(i, 2) << "\n";
  for (int64_t t = 0; t < mesh_B.num_faces(); ++t)
    mesh << "f " << mesh_B.faces(t, 0) + 1 << " " << mesh_B.faces(t, 1) + 1 << " "
         << mesh_B.faces(t, 2) + 1 << "\n";
  std::ofstream s(d + "/samples.xyz");
  for (const Vec3& p : samples) s << p.x() << " " << p.y() << " " << p.z() << "\n";
  std::ofstream(d + "/volume.txt")
      << o.box_B.min.transpose() << " " << o.box_B.max.transpose() << " " << table_z << " "
      << o.voxel_size_m << " " << o.truncation_m << "\n";
}

int Run(const Args& a) {
  std::vector<std::shared_ptr<const ObjectModel>> models;
  models.push_back(*MakeObjectFromMesh(MakeBoxMesh(Vec3(0.06, 0.10, 0.08)), "box", ""));
  models.push_back(*MakeObjectFromMesh(
      RevolveProfile({{0, 0}, {0.035, 0}, {0.035, 0.12}, {0, 0.12}}, 64), "cylinder", ""));
  const ShapeCategory categories[] = {ShapeCategory::kMug,        ShapeCategory::kBottle,
                                      ShapeCategory::kBowl,       ShapeCategory::kSuperquadric,
                                      ShapeCategory::kConvexHull, ShapeCategory::kUnion};
  for (int i = 0; i < a.procedural; ++i) {
    auto m = MakeProceduralObject(categories[i % 6], a.seed + uint64_t(i));
    if (!m.ok()) {
      std::fprintf(stderr, "error: %s\n", m.status().ToString().c_str());
      return 1;
    }
    models.push_back(*m);
  }
  std::printf(
      "| object | single view: points | median | 95%% | coverage | fused: points | median "
      "| 95%% | coverage | integrate ms/view | extract ms | target ms |\n|---|---|---|---|---|"
      "---|---|---|---|---|---|---|\n");
  std::vector<std::string> open3d_rows, completion_rows;
  std::vector<double> hull_normal, hull_p95, turn_normal, turn_p95;
  std::vector<double> integrate_ms, extract_ms, select_ms, cov1, cov2, p95_1, p95_2;
  for (size_t m = 0; m < models.size(); ++m) {
    auto wc = sim::Workcell::Create({});
    if (!wc.ok()) return 1;
    (*wc)->ClearScene();
    const ObjectModel& model = *models[m];
    Pose X_WO = Pose::Identity();
    X_WO.translation() = Vec3(0.1, 0.05, -model.bounds_O.min.z());
    (*wc)->AddObject(models[m], X_WO);
    const Pose X_BW = (*wc)->X_WB().inverse();
    const Vec3 centroid_B = X_BW * X_WO.translation();
    const Vec3 camera_B = X_BW * (*wc)->camera().X_WC.translation();
    const auto q = planning::ViewpointConfigurations(centroid_B, camera_B, 0, sim::Workcell::X_HC(),
                                                     sim::Workcell::StartConfiguration());
    if (q.empty() || !(*wc)->SetJointPositions(q[0]).ok()) {
      std::printf("| %s | no viewpoint IK |\n", model.name.c_str());
      continue;
    }
    const perception::DepthFrame external =
        sim::ToPerceptionFrame((*wc)->CaptureDepth(a.noise, a.seed + 2 * m), (*wc)->X_WB());
    const perception::DepthFrame wrist = sim::ToPerceptionFrame(
        (*wc)->CaptureWristDepth(a.noise, a.seed + 2 * m + 1), (*wc)->X_WB());
    const TriangleMesh mesh_B = TransformMesh(X_BW * X_WO, model.mesh_O);
    const double table_z = (X_BW * Vec3::Zero()).z();
    const std::vector<Vec3> samples = SampleSurface(mesh_B, 1500, table_z + 0.006, a.seed + m);

    perception::TsdfOptions o;
    o.voxel_size_m = a.voxel_m;
    o.truncation_m = a.truncation_m;
    const Aabb bounds_B = TransformBounds(X_BW * X_WO, model.bounds_O);
    o.box_B.min = bounds_B.min - Vec3(0.05, 0.05, 0.0);
    o.box_B.min.z() = table_z - 0.01;
    o.box_B.max = bounds_B.max + Vec3::Constant(0.05);

    // The single view: what perception keeps of the object.
    auto cloud = perception::DepthToCloud(external);
    auto robot =
        perception::RemoveRobot(cloud->cloud_B, external.q, external.finger_opening_m, Links());
    const PointCloud in_box_B = InBoxAboveTable(robot->kept_B, o.box_B, table_z);
    // Then the cluster nearest the object, as the fused cloud's target is chosen.
    auto clusters = perception::ExtractClusters(in_box_B, {});
    if (!clusters.ok() || clusters->clusters.empty()) {
      std::printf("| %s | no cluster in the single view |\n", model.name.c_str());
      continue;
    }
    size_t best = 0;
    for (size_t c = 1; c < clusters->clusters.size(); ++c) {
      if ((clusters->clusters[c].centroid_B - centroid_B).norm() <
          (clusters->clusters[best].centroid_B - centroid_B).norm())
        best = c;
    }
    const PointCloud single_B = perception::SelectRows(in_box_B, clusters->clusters[best].index);
    perception::Plane table_B;
    table_B.normal_B = Vec3::UnitZ();
    table_B.offset_m = -table_z;

    // The single view's hidden side: the hull completion against the half
    // turn (mirror_completion.h), each scored on the true mesh.
    auto normals1 = perception::EstimateNormals(single_B, external.X_BC.translation());
    auto hull = perception::CompleteOnTable(single_B, table_B);
    auto turned = perception::CompleteByHalfTurn(single_B, normals1->normals_B, table_B, external);
    if (hull.ok() && turned.ok()) {
      const InferredScore h = ScoreInferred(hull->points_B, hull->normals_B, single_B, mesh_B,
                                            samples, a.coverage_m, table_z);
      InferredScore t;
      if (turned->found)
        t = ScoreInferred(turned->points_B, turned->normals_B, single_B, mesh_B, samples,
                          a.coverage_m, table_z);
      char line[256];
      std::snprintf(line, sizeof line,
                    "| %s | %.1f mm | %.0f deg | %.0f%% | %s | %.1f mm | %.0f deg | %.0f%% |",
                    model.name.c_str(), h.p95_mm, h.normal_deg, 100 * h.hidden_coverage,
                    turned->found ? "yes" : "no (the hull)", t.p95_mm, t.normal_deg,
                    100 * t.hidden_coverage);
      completion_rows.push_back(line);
      hull_normal.push_back(h.normal_deg);
      hull_p95.push_back(h.p95_mm);
      if (turned->found) {
        turn_normal.push_back(t.normal_deg);
        turn_p95.push_back(t.p95_mm);
      }
    }

    auto volume = perception::TsdfVolume::Create(o);
    if (!volume.ok()) return 1;
    double ms = 0;
    for (const perception::DepthFrame* f : {&external, &wrist}) {
      auto stats = perception::IntegrateWithoutRobot(*f, Links(), {}, &*volume);
      if (!stats.ok()) return 1;
      ms += 1e3 * stats->seconds / 2;
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto surface = volume->ExtractSurface();
    const double extract =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const auto t1 = std::chrono::steady_clock::now();
    auto target = perception::FusedTargetSurface(*surface, *volume, table_B, centroid_B);
    const double select =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    if (!target.ok()) {
      std::printf("| %s | %s |\n", model.name.c_str(), target.status().ToString().c_str());
      continue;
    }
    const Score s1 = ScoreCloud(single_B, mesh_B, samples, a.coverage_m);
    const Score s2 = ScoreCloud(target->points_B, mesh_B, samples, a.coverage_m);
    integrate_ms.push_back(ms);
    extract_ms.push_back(extract);
    select_ms.push_back(select);
    cov1.push_back(s1.coverage);
    cov2.push_back(s2.coverage);
    p95_1.push_back(s1.p95_mm);
    p95_2.push_back(s2.p95_mm);
    std::printf(
        "| %s | %lld | %.2f mm | %.2f mm | %.0f%% | %lld | %.2f mm | %.2f mm | %.0f%% | "
        "%.1f | %.1f | %.1f |\n",
        model.name.c_str(), (long long)s1.points, s1.median_mm, s1.p95_mm, 100 * s1.coverage,
        (long long)s2.points, s2.median_mm, s2.p95_mm, 100 * s2.coverage, ms, extract, select);
    if (!a.score_open3d.empty()) {
      // Open3D's cloud of the same frames against our fused surface, both
      // cropped to the box above the table (no clustering on either).
      const std::string d = a.score_open3d + "/object_" + std::to_string(m);
      std::ifstream xyz(d + "/open3d.xyz");
      std::vector<float> xyz_rows;
      for (Vec3 p; xyz >> p.x() >> p.y() >> p.z();)
        xyz_rows.insert(xyz_rows.end(), {float(p.x()), float(p.y()), float(p.z())});
      double o3d_integrate = NAN, o3d_extract = NAN;
      std::ifstream(d + "/open3d_ms.txt") >> o3d_integrate >> o3d_extract;
      const PointCloud o3d_B = InBoxAboveTable(
          Eigen::Map<const PointCloud>(xyz_rows.data(), int64_t(xyz_rows.size() / 3), 3), o.box_B,
          table_z);
      const Score ours = ScoreCloud(InBoxAboveTable(surface->points_B, o.box_B, table_z), mesh_B,
                                    samples, a.coverage_m);
      const Score so = ScoreCloud(o3d_B, mesh_B, samples, a.coverage_m);
      char line[256];
      std::snprintf(line, sizeof line,
                    "| %s | %.2f / %.2f mm, %.0f%% | %.2f / %.2f mm, %.0f%% | %.1f / %.1f ms | "
                    "%.1f / %.1f ms |",
                    model.name.c_str(), ours.median_mm, ours.p95_mm, 100 * ours.coverage,
                    so.median_mm, so.p95_mm, 100 * so.coverage, ms, o3d_integrate, extract,
                    o3d_extract);
      open3d_rows.push_back(line);
    }
    if (!a.dump.empty())
      WriteDump(a.dump, int(m), external, wrist, mesh_B, samples, o, table_z, model.name);

    if (!a.png.empty() && int(m) == a.picture) {
      const CameraIntrinsics k = SideIntrinsics();
      const Pose X_BC = SideCamera_B(centroid_B, camera_B);
      RgbImage img(2 * k.width, k.height, 255);
      std::vector<std::array<uint8_t, 3>> c_single(size_t(single_B.rows()), kOrange);
      std::vector<std::array<uint8_t, 3>> c_inf1(size_t(hull->points_B.rows()), kGrey);
      DrawPanel({{&single_B, &normals1->normals_B, c_single},
                 {&hull->points_B, &hull->normals_B, c_inf1}},
                X_BC, k, 0, &img);
      // One view blue, both green.
      std::vector<std::array<uint8_t, 3>> c_fused;
      for (uint8_t n : target->num_views) c_fused.push_back(n >= 2 ? kGreen : kBlue);
      std::vector<std::array<uint8_t, 3>> c_inf2(size_t(target->inferred_points_B.rows()), kGrey);
      DrawPanel({{&target->points_B, &target->normals_B, c_fused},
                 {&target->inferred_points_B, &target->inferred_normals_B, c_inf2}},
                X_BC, k, k.width, &img);
      if (!WritePanels(a.png, k, &img)) return 1;
    }
    if (!a.png_completion.empty() && int(m) == a.picture && hull.ok() && turned.ok() &&
        turned->found) {
      // The single view with the hull completion, beside it with the half
      // turn (purple) and the hull's fill (grey), from the same side camera.
      const CameraIntrinsics k = SideIntrinsics();
      const Pose X_BC = SideCamera_B(centroid_B, camera_B);
      RgbImage img(2 * k.width, k.height, 255);
      std::vector<std::array<uint8_t, 3>> c_single(size_t(single_B.rows()), kOrange);
      std::vector<std::array<uint8_t, 3>> c_hull(size_t(hull->points_B.rows()), kGrey);
      std::vector<std::array<uint8_t, 3>> c_turn(size_t(turned->points_B.rows()), kGrey);
      std::fill(c_turn.begin(), c_turn.begin() + turned->turned, kPurple);
      DrawPanel({{&single_B, &normals1->normals_B, c_single},
                 {&hull->points_B, &hull->normals_B, c_hull}},
                X_BC, k, 0, &img);
      DrawPanel({{&single_B, &normals1->normals_B, c_single},
                 {&turned->points_B, &turned->normals_B, c_turn}},
                X_BC, k, k.width, &img);
      if (!WritePanels(a.png_completion, k, &img)) return 1;
    }
  }
  if (!open3d_rows.empty()) {
    std::printf(
        "\n| object | ours: median / 95%% |distance|, coverage | Open3D "
        "ScalableTSDFVolume | integrate a view: ours / Open3D | extract: ours / Open3D "
        "|\n|---|---|---|---|---|\n");
    for (const std::string& r : open3d_rows) std::printf("%s\n", r.c_str());
  }
  std::printf(
      "\nThe single view's hidden side (points above the table): the hull completion "
      "against the half turn about the vertical\n\n| object | hull: 95%% |distance| | "
      "median normal error | hidden surface covered | half turn found | 95%% |distance| | "
      "median normal error | hidden surface covered |\n|---|---|---|---|---|---|---|---|\n");
  for (const std::string& r : completion_rows) std::printf("%s\n", r.c_str());
  std::printf(
      "\nmedian over objects: hull %.1f mm, %.0f deg; half turn (where found) %.1f mm, %.0f "
      "deg\n",
      Quantile(hull_p95, 0.5), Quantile(hull_normal, 0.5), Quantile(turn_p95, 0.5),
      Quantile(turn_normal, 0.5));
  std::printf(
      "\nmedian over objects: coverage %.0f%% single view, %.0f%% fused; 95%% |distance| "
      "%.2f mm single view, %.2f mm fused; integrate %.1f ms per view, extract %.1f ms, "
      "target %.1f ms\n",
      100 * Quantile(cov1, 0.5), 100 * Quantile(cov2, 0.5), Quantile(p95_1, 0.5),
      Quantile(p95_2, 0.5), Quantile(integrate_ms, 0.5), Quantile(extract_ms, 0.5),
      Quantile(select_ms, 0.5));
  return 0;
}

}  // namespace
}  // namespace scn

int main(int argc, char** argv) {
  scn::Args a;
  CLI::App app{"scn_bench_fusion: the wrist look's fused cloud against the single external view"};
  app.add_option("--procedural", a.procedural, "procedural objects after the box and the cylinder")
      ->capture_default_str();
  app.add_option("--seed", a.seed, "seed of the first procedural object")->capture_default_str();
  app.add_option("--voxel", a.voxel_m, "voxel size, m")->capture_default_str();
  app.add_option("--truncation", a.truncation_m, "truncation, m")->capture_default_str();
  app.add_flag("--noise", a.noise, "the simulator's depth noise model on both cameras");
  app.add_option("--dump", a.dump, "write every object's frames, mesh and samples under DIR");
  app.add_option("--score-open3d", a.score_open3d,
                 "score the clouds open3d_compare wrote into this --dump folder the same way");
  app.add_option("--png", a.png, "draw the single view beside the fused cloud of one object");
  app.add_option("--png-completion", a.png_completion,
                 "draw the single view's hull completion beside its half turn for one object");
  app.add_option("--picture", a.picture,
                 "the object --png draws (0 box, 1 cylinder, 2 on "
                 "procedural)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  return scn::Run(a);
}
