// Mass properties, convex hulls and stable resting poses of closed meshes.
#pragma once

#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn {

Aabb ComputeBounds(const TriangleMesh& mesh);
// Of any n x 3 float cloud (a PointCloud, or a Map over flat rows);
// zero for no rows.
Aabb ComputeBounds(const Eigen::Ref<const PointCloud>& cloud);

// Signed volume by the divergence theorem (m^3); positive for outward faces.
// A mesh made of several closed shells counts each shell.
double ComputeVolume(const TriangleMesh& mesh);
// Centre of mass of the enclosed solid, uniform density. A mesh that encloses
// no volume (open, flat) gets its area-weighted surface centroid instead.
Vec3 ComputeCenterOfMass(const TriangleMesh& mesh);
double ComputeSurfaceArea(const TriangleMesh& mesh);

// Convex hull of the vertices (triangulated, outward faces). Fails with
// InvalidArgument when the points are degenerate (fewer than 4, coplanar).
absl::StatusOr<TriangleMesh> ComputeConvexHull(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& points);
absl::StatusOr<TriangleMesh> ComputeConvexHull(const TriangleMesh& mesh);

// A resting pose: X_TO places the object (its mesh frame O) on a table
// frame T whose z = 0 plane is the table top, the resting face down, the
// centre of mass above the table origin (x = y = 0), yaw arbitrary.
struct StablePose {
  Pose X_TO;
  double probability = 0;  // sums to 1 over the returned poses
};

// Stable poses: faces (coplanar hull facets merged) of the convex hull that
// the centre of mass projects into, with probability proportional to the
// solid angle that face subtends from the centre of mass. Sorted by
// descending probability; poses below `min_probability` are dropped (and the
// rest renormalised), which may leave none. InvalidArgument for an empty or
// invalid mesh, a degenerate hull, or min_probability outside [0, 1].
absl::StatusOr<std::vector<StablePose>> ComputeStablePoses(const TriangleMesh& mesh,
                                                           double min_probability = 0.0);

// Samples n points on the surface, area-weighted, seeded, deterministic.
// No rows when n <= 0 or the mesh has no faces.
PointCloud SampleSurfacePoints(const TriangleMesh& mesh, int n, uint64_t seed);

}  // namespace scn
