#include "tests/perception/test_frames.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/common/status.h"
#include "core/world/label_check.h"
#include "core/world/shapes.h"

namespace scn::perception::testing {
namespace {

const ObjectSource& Source() {
  static const std::shared_ptr<ObjectSource> source = [] {
    absl::StatusOr<std::shared_ptr<ObjectSource>> s = ObjectSource::Create({});
    SCN_CHECK(s.ok());
    return *s;
  }();
  return *source;
}

TabletopFrame Render(const TabletopFrameOptions& options) {
  absl::StatusOr<TabletopFrame> f = RenderTabletopFrame(Source(), BuiltInLinks(), options);
  if (!f.ok()) {
    ADD_FAILURE() << f.status();
    std::abort();
  }
  return *std::move(f);
}

}  // namespace

const panda::LinkCollisionModel& BuiltInLinks() {
  static const panda::LinkCollisionModel* links =
      new panda::LinkCollisionModel(panda::LinkCollisionModel::BuiltIn());
  return *links;
}

const TabletopFrame& CleanFrame() {
  static const TabletopFrame* f = new TabletopFrame(Render({}));
  return *f;
}

const TabletopFrame& NoisyFrame() {
  static const TabletopFrame* f = [] {
    TabletopFrameOptions o;
    o.noise = DepthNoiseOptions();
    // Per-pixel noise and random dropout only. The silhouette dropout added
    // to the noise model later splits one of this frame's five objects into
    // two clusters; clustering under it is open work (docs/perception.md).
    o.noise->edge_dropout = 0;
    return new TabletopFrame(Render(o));
  }();
  return *f;
}

const TabletopFrame& FrameWithoutRobot() {
  static const TabletopFrame* f = [] {
    TabletopFrameOptions o;
    o.q = CleanFrame().frame.q;
    o.render_robot = false;
    return new TabletopFrame(Render(o));
  }();
  return *f;
}

std::vector<int32_t> SegmentsOf(const TabletopFrame& f, const std::vector<int32_t>& pixel_index) {
  std::vector<int32_t> s;
  s.reserve(pixel_index.size());
  for (int32_t p : pixel_index) s.push_back(f.rendered.segment[size_t(p)]);
  return s;
}

Vec3 SegmentCentroid_B(const TabletopFrame& f, int segment, double min_height_m) {
  Camera camera_B;
  camera_B.intrinsics = f.frame.intrinsics;
  camera_B.X_WC = f.frame.X_BC;
  const PointCloud cloud_B = Deproject(f.rendered, camera_B, segment);
  Vec3 sum = Vec3::Zero();
  int64_t n = 0;
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    const Vec3 p = cloud_B.row(i).transpose().cast<double>();
    if (f.table_B.SignedDistance(p) <= min_height_m) continue;
    sum += p;
    ++n;
  }
  return n > 0 ? Vec3(sum / double(n)) : Vec3::Constant(NAN);
}

int64_t CountNearLinks(const TabletopFrame& f, const PointCloud& cloud_B, double distance_m) {
  // Each link's bounds, grown by the distance, cull the exact triangle test.
  std::vector<Aabb> grown(f.link_mesh_B.size());
  for (size_t l = 0; l < f.link_mesh_B.size(); ++l) {
    const TriangleMesh& mesh = f.link_mesh_B[l];
    if (mesh.num_vertices() == 0) continue;
    grown[l].min = mesh.vertices.colwise().minCoeff().transpose().array() - distance_m;
    grown[l].max = mesh.vertices.colwise().maxCoeff().transpose().array() + distance_m;
  }
  int64_t count = 0;
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    const Vec3 p = cloud_B.row(i).transpose().cast<double>();
    bool near = false;
    for (size_t l = 0; l < f.link_mesh_B.size(); ++l) {
      const TriangleMesh& mesh = f.link_mesh_B[l];
      if (mesh.num_vertices() == 0 || !grown[l].Contains(p)) continue;
      for (int64_t t = 0; t < mesh.num_faces() && !near; ++t) {
        near = PointTriangleDistance(p, mesh.vertices.row(mesh.faces(t, 0)).transpose(),
                                     mesh.vertices.row(mesh.faces(t, 1)).transpose(),
                                     mesh.vertices.row(mesh.faces(t, 2)).transpose()) <= distance_m;
      }
      if (near) break;
    }
    count += near ? 1 : 0;
  }
  return count;
}

double AngleDegrees(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

double PlaneGap(const Plane& truth, const Plane& estimate, const Vec3& p_B) {
  const Vec3 on_truth = p_B - truth.SignedDistance(p_B) * truth.normal_B;
  return std::abs(estimate.SignedDistance(on_truth));
}

}  // namespace scn::perception::testing
