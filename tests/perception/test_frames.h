// Seeded rendered frames shared by the perception tests, and ground truth
// read from the renderer's segment ids (tests only: perception never sees it).
#pragma once

#include <cstdint>
#include <vector>

#include "core/perception/tabletop_frame.h"

namespace scn::perception::testing {

// Seed 1, five objects, the robot's hand over the table; noise-free.
const TabletopFrame& CleanFrame();
// The same scene with the project's default depth noise.
const TabletopFrame& NoisyFrame();
// The same scene without the robot in the picture (same q).
const TabletopFrame& FrameWithoutRobot();
const panda::LinkCollisionModel& BuiltInLinks();

// The rendered segment id of each pixel in `pixel_index` (row-major).
std::vector<int32_t> SegmentsOf(const TabletopFrame& f, const std::vector<int32_t>& pixel_index);
// Centroid in B of the pixels of `segment` higher than min_height_m above
// the true table (what a cluster of that object should hold).
Vec3 SegmentCentroid_B(const TabletopFrame& f, int segment, double min_height_m);
// How many rows of cloud_B lie within `distance_m` of a rendered link surface.
int64_t CountNearLinks(const TabletopFrame& f, const PointCloud& cloud_B, double distance_m);
// Degrees between two unit normals, and the distance (m) between the planes
// at the true plane's point nearest `p_B`.
double AngleDegrees(const Vec3& a, const Vec3& b);
double PlaneGap(const Plane& truth, const Plane& estimate, const Vec3& p_B);

}  // namespace scn::perception::testing
