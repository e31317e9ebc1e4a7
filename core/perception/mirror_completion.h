// The far side of an object seen from one camera, by a half turn about a
// vertical axis that the camera's own depth image places.
//
// Most tabletop objects look the same turned half way about the vertical
// through their centre: boxes on a face, upright cylinders, cans, bottles,
// bowls and mugs (less the handle), lying cylinders, spheres. The hidden
// side is then the seen one turned: p' = c + R(p - c) with R the half turn
// about the table's normal, the normal turned alike, so a measured contact
// gets the opposite face at its own height, with the normal a grasp will
// meet. (shape_completion.h's hull gives every hidden face a vertical wall
// with a horizontal normal, at the seen extent, which stops short of a
// curved far side.)
//
// The axis: across the view (the camera's horizontal direction d toward
// the object) it is the middle of the seen extent; along d it is searched,
// step_m apart, from max_back_m before the middle of the seen extent to
// max_shift_m past it, each position tested against the image: a turned
// point that lands more than seen_margin_m in front of the depth the
// camera measured at its pixel would have been seen. Too near the camera,
// the far rims seen turn to points in front of the near face; too far, the
// near face turns to points beyond the far rim, in front of the table.
// The axis taken is the farthest of the first run of positions where at
// most max_seen_share of the tested points are contradicted (the largest
// object the image allows, erring toward collision); none when no position
// passes (an object far from this symmetry: the caller keeps the hull).
//
// CompleteByHalfTurn adds, under the turned and seen points, what the
// turn leaves open: the hull completion's walls (fill_walls) and bottom
// where no seen or turned point lies within fill_gap_m.
//
// Frames: everything in the robot base frame B; the camera pose is the
// frame's X_BC. Units: metres.
#pragma once

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/perception/depth_to_cloud.h"
#include "core/perception/shape_completion.h"
#include "core/perception/table_plane.h"

namespace scn::perception {

struct MirrorCompletionOptions {
  double step_m = 0.002;      // axis positions tried along the view
  double max_back_m = 0.03;   // before the middle of the seen extent, at most
  double max_shift_m = 0.05;  // past it, at most
  // A reflected point this much in front of the measured depth at its pixel
  // would have been seen (about twice the depth noise's difference at 2 m).
  double seen_margin_m = 0.015;
  double max_seen_share = 0.02;  // of the reflected points tested
  // Turned points within this of a seen point are left out: that part of
  // the surface was measured.
  double min_gap_m = 0.004;
  // CompleteByHalfTurn: hull points farther than this from every seen and
  // turned point fill what the turn leaves open.
  double fill_gap_m = 0.008;
  // CompleteByHalfTurn fills with the hull's walls and bottom; false: its
  // bottom only (a hull wall stands where a bowl's or a lying cylinder's
  // side curves in under it).
  bool fill_walls = true;
};

struct MirroredSurface {
  bool found = false;            // false: no axis position passed (the surface is empty)
  PointCloud points_B;           // the turned points kept (not within min_gap_m of a seen one)
  PointCloud normals_B;          // unit, outward
  Vec3 centre_B = Vec3::Zero();  // on the axis, at half the seen height
  double shift_m = 0;            // the axis past the middle of the seen extent (< 0: before it)
  double seen_share = 0;         // of the turned points tested, those the image contradicts there
  int positions_tried = 0;
};

// InvalidArgument for non-finite points or normals, a row count mismatch,
// a non-unit table normal, bad options or an invalid frame
// (ValidateFrame). Fewer than 3 points give found = false.
absl::StatusOr<MirroredSurface> TurnAboutVertical(const PointCloud& points_B,
                                                  const PointCloud& normals_B, const Plane& table_B,
                                                  const DepthFrame& frame,
                                                  const MirrorCompletionOptions& options = {});

// The hidden surface of one object: the turned points, then the hull
// completion's walls and bottom (over the seen and turned points) where
// neither lies within fill_gap_m; found = false when no axis passed (the
// result is then empty: call CompleteOnTable). Errors: TurnAboutVertical's
// and CompleteOnTable's.
struct HalfTurnSurface {
  bool found = false;
  PointCloud points_B, normals_B;  // inferred only, unit outward normals
  int64_t turned = 0;              // the first rows: the turned points; the rest the hull's fill
  MirroredSurface turn;            // the axis search (its clouds moved out)
};
absl::StatusOr<HalfTurnSurface> CompleteByHalfTurn(const PointCloud& points_B,
                                                   const PointCloud& normals_B,
                                                   const Plane& table_B, const DepthFrame& frame,
                                                   const MirrorCompletionOptions& options = {},
                                                   const ShapeCompletionOptions& hull = {});

}  // namespace scn::perception
