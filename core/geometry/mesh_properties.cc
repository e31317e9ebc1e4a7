#include "core/geometry/mesh_properties.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <unordered_set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "core/common/random.h"
#include "core/common/status.h"

extern "C" {
#include <libqhull_r/libqhull_r.h>
}

namespace scn {
namespace {

using VertexMatrix = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

Vec3 Vertex(const TriangleMesh& mesh, int64_t i) { return mesh.vertices.row(i).transpose(); }

// Face indices are an invariant of TriangleMesh; a mesh that breaks it is a
// bug in whoever built it.
void CheckFaceIndices(const TriangleMesh& mesh) {
  if (mesh.num_faces() == 0) return;
  SCN_CHECK(mesh.faces.minCoeff() >= 0 && mesh.faces.maxCoeff() < mesh.num_vertices());
}

absl::Status ValidateMesh(const TriangleMesh& mesh, absl::string_view what) {
  if (mesh.num_faces() == 0)
    return absl::InvalidArgumentError(absl::StrCat(what, ": mesh has no faces"));
  if (!mesh.vertices.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": mesh has NaN or infinite vertices"));
  }
  if (mesh.faces.minCoeff() < 0 || mesh.faces.maxCoeff() >= mesh.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": face vertex index out of range"));
  }
  return absl::OkStatus();
}

// Signed volume and first moment of the solid, taken about `o` (a point near
// the mesh, which keeps the sums well conditioned far from the origin).
struct MassIntegrals {
  double volume = 0;
  Vec3 moment = Vec3::Zero();  // integral of (p - o) dV
};

MassIntegrals Integrate(const TriangleMesh& mesh, const Vec3& o) {
  MassIntegrals m;
  double six_volume = 0;
  Vec3 moment24 = Vec3::Zero();
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = Vertex(mesh, mesh.faces(f, 0)) - o;
    const Vec3 b = Vertex(mesh, mesh.faces(f, 1)) - o;
    const Vec3 c = Vertex(mesh, mesh.faces(f, 2)) - o;
    const double v6 = a.dot(b.cross(c));  // 6 x signed volume of tetrahedron (o, a, b, c)
    six_volume += v6;
    moment24 += v6 * (a + b + c);  // centroid (a + b + c) / 4, relative to o
  }
  m.volume = six_volume / 6.0;
  m.moment = moment24 / 24.0;
  return m;
}

double Scale(const TriangleMesh& mesh) {
  return mesh.num_vertices() == 0 ? 0.0 : ComputeBounds(mesh).extent().norm();
}

// Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom and
// Strackee), unsigned.
double SolidAngle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = std::abs(a.dot(b.cross(c)));
  const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
  double omega = 2.0 * std::atan2(num, den);
  if (omega < 0) omega += 2.0 * M_PI;
  return omega;
}

// Closes a FILE* and frees an open_memstream buffer.
class ErrorStream {
 public:
  ErrorStream() {
    file_ = open_memstream(&buf_, &len_);
    if (file_ == nullptr) file_ = std::fopen("/dev/null", "w");
  }
  ~ErrorStream() {
    if (file_ != nullptr) std::fclose(file_);
    std::free(buf_);
  }
  ErrorStream(const ErrorStream&) = delete;
  ErrorStream& operator=(const ErrorStream&) = delete;
  FILE* file() const { return file_; }
  // First line of what qhull wrote, for the status message.
  std::string FirstLine() {
    if (file_ != nullptr) std::fflush(file_);
    if (buf_ == nullptr) return "";
    std::string s(buf_, len_);
    const size_t nl = s.find('\n');
    return nl == std::string::npos ? s : s.substr(0, nl);
  }

 private:
  FILE* file_ = nullptr;
  char* buf_ = nullptr;
  size_t len_ = 0;
};

}  // namespace

Aabb ComputeBounds(const TriangleMesh& mesh) {
  Aabb box;
  if (mesh.num_vertices() == 0) return box;
  box.min = mesh.vertices.colwise().minCoeff().transpose();
  box.max = mesh.vertices.colwise().maxCoeff().transpose();
  return box;
}

Aabb ComputeBounds(const Eigen::Ref<const PointCloud>& cloud) {
  Aabb box;
  if (cloud.rows() == 0) return box;
  box.min = cloud.colwise().minCoeff().transpose().cast<double>();
  box.max = cloud.colwise().maxCoeff().transpose().cast<double>();
  return box;
}

double ComputeVolume(const TriangleMesh& mesh) {
  CheckFaceIndices(mesh);
  if (mesh.num_faces() == 0) return 0;
  return Integrate(mesh, ComputeBounds(mesh).center()).volume;
}

Vec3 ComputeCenterOfMass(const TriangleMesh& mesh) {
  CheckFaceIndices(mesh);
  if (mesh.num_vertices() == 0) return Vec3::Zero();
  const Vec3 o = ComputeBounds(mesh).center();
  const MassIntegrals m = Integrate(mesh, o);
  const double scale = Scale(mesh);
  if (std::abs(m.volume) > 1e-12 * scale * scale * scale && std::isfinite(m.volume)) {
    return o + m.moment / m.volume;
  }
  // No enclosed volume (open or flat mesh): the area-weighted surface
  // centroid, or the vertex mean when there is no area either.
  Vec3 sum = Vec3::Zero();
  double area = 0;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = Vertex(mesh, mesh.faces(f, 0));
    const Vec3 b = Vertex(mesh, mesh.faces(f, 1));
    const Vec3 c = Vertex(mesh, mesh.faces(f, 2));
    const double w = 0.5 * (b - a).cross(c - a).norm();
    sum += w * (a + b + c) / 3.0;
    area += w;
  }
  if (area > 0) return sum / area;
  return mesh.vertices.colwise().mean().transpose();
}

double ComputeSurfaceArea(const TriangleMesh& mesh) {
  CheckFaceIndices(mesh);
  double area = 0;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = Vertex(mesh, mesh.faces(f, 0));
    const Vec3 b = Vertex(mesh, mesh.faces(f, 1));
    const Vec3 c = Vertex(mesh, mesh.faces(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

absl::StatusOr<TriangleMesh> ComputeConvexHull(const VertexMatrix& points) {
  const int64_t n = points.rows();
  if (n < 4) {
    return absl::InvalidArgumentError(absl::StrCat("convex hull needs at least 4 points, got ", n));
  }
  if (n > std::numeric_limits<int>::max()) {
    return absl::InvalidArgumentError(absl::StrCat("convex hull of ", n, " points: too many"));
  }
  if (!points.allFinite()) {
    return absl::InvalidArgumentError("convex hull: points have NaN or infinite coordinates");
  }
  // qhull keeps a pointer to the coordinates; it may not modify ours.
  std::vector<coordT> coords(points.data(), points.data() + 3 * n);
  ErrorStream err;
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, err.file());
  char options[] = "qhull Qt";  // triangulated output
  const int exitcode =
      qh_new_qhull(qh, 3, static_cast<int>(n), coords.data(), False, options, nullptr, err.file());
  absl::Status status;
  TriangleMesh hull;
  if (exitcode != 0) {
    status = absl::InvalidArgumentError(
        absl::StrCat("convex hull failed (qhull exit code ", exitcode,
                     "; points may be coplanar or degenerate): ", err.FirstLine()));
  } else {
    std::vector<int32_t> remap(static_cast<size_t>(n), -1);
    std::vector<Vec3> verts;
    std::vector<std::array<int32_t, 3>> tris;
    facetT* facet;
    FORALLfacets {
      if (qh_setsize(qh, facet->vertices) != 3) {
        status = absl::InternalError("qhull returned a non-triangular facet despite 'Qt'");
        break;
      }
      std::array<int32_t, 3> tri;
      std::array<Vec3, 3> p;
      int k = 0;
      vertexT* vertex;
      vertexT** vertexp;
      FOREACHvertex_(facet->vertices) {
        const int id = qh_pointid(qh, vertex->point);
        SCN_CHECK(id >= 0 && id < n);
        if (remap[id] < 0) {
          remap[id] = static_cast<int32_t>(verts.size());
          verts.push_back(points.row(id).transpose());
        }
        tri[k] = remap[id];
        p[k] = points.row(id).transpose();
        ++k;
      }
      // Wind the triangle so its normal agrees with qhull's outward facet
      // normal; for a degenerate sliver fall back on qhull's orientation flag.
      const Vec3 outward(facet->normal[0], facet->normal[1], facet->normal[2]);
      const double d = (p[1] - p[0]).cross(p[2] - p[0]).dot(outward);
      const bool flip = d != 0 ? d < 0 : !facet->toporient;
      if (flip) std::swap(tri[1], tri[2]);
      tris.push_back(tri);
    }
    if (status.ok()) {
      hull.vertices.resize(static_cast<int64_t>(verts.size()), 3);
      for (size_t i = 0; i < verts.size(); ++i) hull.vertices.row(i) = verts[i].transpose();
      hull.faces.resize(static_cast<int64_t>(tris.size()), 3);
      for (size_t i = 0; i < tris.size(); ++i) {
        for (int k = 0; k < 3; ++k) hull.faces(i, k) = tris[i][k];
      }
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (!status.ok()) return status;
  if (hull.num_faces() < 4) return absl::InvalidArgumentError("convex hull is degenerate");
  return hull;
}

absl::StatusOr<TriangleMesh> ComputeConvexHull(const TriangleMesh& mesh) {
  return ComputeConvexHull(mesh.vertices);
}

absl::StatusOr<std::vector<StablePose>> ComputeStablePoses(const TriangleMesh& mesh,
                                                           double min_probability) {
  if (!(min_probability >= 0 && min_probability <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("stable poses: min_probability ", min_probability, " not in [0, 1]"));
  }
  SCN_RETURN_IF_ERROR(ValidateMesh(mesh, "stable poses"));
  SCN_ASSIGN_OR_RETURN(const TriangleMesh hull, ComputeConvexHull(mesh.vertices));
  const double scale = Scale(hull);
  // An open or flat mesh has no enclosed volume; its hull stands in.
  const double volume = ComputeVolume(mesh);
  const Vec3 com = std::abs(volume) > 1e-9 * scale * scale * scale ? ComputeCenterOfMass(mesh)
                                                                   : ComputeCenterOfMass(hull);

  // Group hull triangles by plane. A convex polytope has one face per outward
  // normal, so a tight normal test (plus the offset, against noise) suffices.
  // Groups are bucketed by quantized normal to avoid a quadratic search.
  constexpr double kAngleTol = 1e-6;               // radians
  const double offset_tol = 1e-6 * scale;          // metres
  const double min_area2 = 1e-24 * scale * scale;  // |cross| of a sliver, ignored
  struct Group {
    Vec3 normal;        // first member's unit normal (the comparison key)
    double offset = 0;  // plane: normal . x = offset
    Vec3 area_normal = Vec3::Zero();
    std::vector<int64_t> faces;
  };
  std::vector<Group> groups;
  std::map<std::array<int64_t, 3>, std::vector<int>> buckets;
  constexpr double kCell = 1e-3;
  const auto cell_of = [&](const Vec3& nrm) {
    return std::array<int64_t, 3>{static_cast<int64_t>(std::floor(nrm.x() / kCell)),
                                  static_cast<int64_t>(std::floor(nrm.y() / kCell)),
                                  static_cast<int64_t>(std::floor(nrm.z() / kCell))};
  };
  for (int64_t f = 0; f < hull.num_faces(); ++f) {
    const Vec3 a = Vertex(hull, hull.faces(f, 0));
    const Vec3 b = Vertex(hull, hull.faces(f, 1));
    const Vec3 c = Vertex(hull, hull.faces(f, 2));
    const Vec3 cross = (b - a).cross(c - a);
    const double len = cross.norm();
    if (!(len > min_area2)) continue;
    const Vec3 nrm = cross / len;
    const double offset = nrm.dot((a + b + c) / 3.0);
    const std::array<int64_t, 3> cell = cell_of(nrm);
    int found = -1;
    for (int64_t dx = -1; dx <= 1 && found < 0; ++dx) {
      for (int64_t dy = -1; dy <= 1 && found < 0; ++dy) {
        for (int64_t dz = -1; dz <= 1 && found < 0; ++dz) {
          const auto it = buckets.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
          if (it == buckets.end()) continue;
          for (const int g : it->second) {
            const Group& grp = groups[g];
            if (grp.normal.dot(nrm) > 0 && grp.normal.cross(nrm).norm() < kAngleTol &&
                std::abs(grp.offset - offset) < offset_tol) {
              found = g;
              break;
            }
          }
        }
      }
    }
    if (found < 0) {
      found = static_cast<int>(groups.size());
      groups.push_back(Group{nrm, offset, Vec3::Zero(), {}});
      buckets[cell].push_back(found);
    }
    groups[found].faces.push_back(f);
    groups[found].area_normal += cross;
  }

  // Keep the facets the centre of mass projects strictly inside of.
  struct Candidate {
    Vec3 normal;
    double offset;
    double weight;  // solid angle / 4 pi
  };
  std::vector<Candidate> kept;
  const double inside_tol = 1e-9 * scale;
  for (const Group& grp : groups) {
    const Vec3 nrm = grp.area_normal.normalized();
    double offset = 0, omega = 0;
    std::unordered_set<uint64_t> edges;
    const auto edge_key = [](int32_t u, int32_t v) {
      return (static_cast<uint64_t>(static_cast<uint32_t>(u)) << 32) | static_cast<uint32_t>(v);
    };
    for (const int64_t f : grp.faces) {
      const Vec3 a = Vertex(hull, hull.faces(f, 0));
      const Vec3 b = Vertex(hull, hull.faces(f, 1));
      const Vec3 c = Vertex(hull, hull.faces(f, 2));
      offset += nrm.dot(a + b + c) / 3.0;
      omega += SolidAngle(a - com, b - com, c - com);
      for (int k = 0; k < 3; ++k)
        edges.insert(edge_key(hull.faces(f, k), hull.faces(f, (k + 1) % 3)));
    }
    offset /= static_cast<double>(grp.faces.size());
    const Vec3 p = com - (nrm.dot(com) - offset) * nrm;
    // The merged facet is a convex polygon, wound counter-clockwise about
    // nrm: p is strictly inside when it is strictly left of every boundary
    // edge (an edge whose reverse is not in the group).
    bool inside = true;
    int boundary = 0;
    for (const uint64_t key : edges) {
      const int32_t u = static_cast<int32_t>(key >> 32);
      const int32_t v = static_cast<int32_t>(key & 0xffffffffu);
      if (edges.count(edge_key(v, u)) > 0) continue;
      ++boundary;
      const Vec3 pu = Vertex(hull, u), pv = Vertex(hull, v);
      const Vec3 e = pv - pu;
      const double dist = nrm.dot(e.cross(p - pu)) / e.norm();
      if (!(dist > inside_tol)) {
        inside = false;
        break;
      }
    }
    if (inside && boundary >= 3) kept.push_back({nrm, offset, omega / (4.0 * M_PI)});
  }
  if (kept.empty()) {
    return absl::InvalidArgumentError(
        "stable poses: the centre of mass projects inside no hull facet");
  }
  const auto normalise = [](std::vector<Candidate>* cands) {
    double total = 0;
    for (const Candidate& c : *cands) total += c.weight;
    for (Candidate& c : *cands) c.weight /= total;
  };
  normalise(&kept);
  std::stable_sort(kept.begin(), kept.end(),
                   [](const Candidate& a, const Candidate& b) { return a.weight > b.weight; });
  kept.erase(std::remove_if(kept.begin(), kept.end(),
                            [&](const Candidate& c) { return c.weight < min_probability; }),
             kept.end());
  std::vector<StablePose> poses;
  if (kept.empty()) return poses;
  normalise(&kept);

  for (const Candidate& c : kept) {
    // Rotate the facet normal to -z, then move the facet plane to z = 0 and
    // the centre of mass over the origin: X_TO = [R, -R p], p the centre of
    // mass projected onto the facet plane.
    const Mat3 R = Eigen::Quaterniond::FromTwoVectors(c.normal, -Vec3::UnitZ())
                       .normalized()
                       .toRotationMatrix();
    const Vec3 p = com - (c.normal.dot(com) - c.offset) * c.normal;
    StablePose pose;
    pose.X_TO = Pose::Identity();
    pose.X_TO.linear() = R;
    pose.X_TO.translation() = -(R * p);
    pose.probability = c.weight;
    poses.push_back(pose);
  }
  return poses;
}

PointCloud SampleSurfacePoints(const TriangleMesh& mesh, int n, uint64_t seed) {
  CheckFaceIndices(mesh);
  if (n <= 0 || mesh.num_faces() == 0) return PointCloud(0, 3);
  const int64_t nf = mesh.num_faces();
  std::vector<double> cumulative(static_cast<size_t>(nf));
  double total = 0;
  for (int64_t f = 0; f < nf; ++f) {
    const Vec3 a = Vertex(mesh, mesh.faces(f, 0));
    const Vec3 b = Vertex(mesh, mesh.faces(f, 1));
    const Vec3 c = Vertex(mesh, mesh.faces(f, 2));
    const double area = 0.5 * (b - a).cross(c - a).norm();
    total += std::isfinite(area) ? area : 0.0;
    cumulative[f] = total;
  }
  Rng rng(seed);
  PointCloud cloud(n, 3);
  for (int i = 0; i < n; ++i) {
    int64_t f;
    if (total > 0) {
      const double u = rng.Uniform() * total;
      f = std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin();
      f = std::min(f, nf - 1);
    } else {
      f = rng.UniformInt(0, nf - 1);  // all faces degenerate: any will do
    }
    // Uniform on the triangle: sqrt warps the first coordinate.
    const double s = std::sqrt(rng.Uniform());
    const double t = rng.Uniform();
    const Vec3 a = Vertex(mesh, mesh.faces(f, 0));
    const Vec3 b = Vertex(mesh, mesh.faces(f, 1));
    const Vec3 c = Vertex(mesh, mesh.faces(f, 2));
    const Vec3 p = (1 - s) * a + s * (1 - t) * b + s * t * c;
    cloud.row(i) = p.cast<float>().transpose();
  }
  return cloud;
}

}  // namespace scn
