// Convex polygons in the plane, for footprints: an object's support region
// on the table (the simulator's stability test) and its outline seen from
// above (shape completion in perception).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace scn {

using Polygon2d = std::vector<Eigen::Vector2d>;

// Convex hull (Andrew's monotone chain), counter-clockwise, collinear points
// dropped. Fewer than 3 input points are returned as they are.
Polygon2d ConvexHull2d(std::vector<Eigen::Vector2d> points);

// The convex polygon clipped to the box [lo, hi] (Sutherland-Hodgman).
Polygon2d ClipToBox(Polygon2d polygon, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);

// The smallest distance between two parallel lines enclosing the convex
// polygon (its width in its narrowest direction: what a parallel gripper
// must span); 0 for fewer than 3 vertices.
double MinWidth(const Polygon2d& hull);

// True when q lies in the counter-clockwise convex polygon (boundary
// included); false for fewer than 3 vertices.
bool InsideConvex(const Polygon2d& hull, const Eigen::Vector2d& q);

}  // namespace scn
