// An independent check of the FCL labels: a dense point-sampled signed
// distance test that shares no code with FCL. Points are sampled on the
// query surface (and on each scene object's surface, for containment);
// the signed distance of each point to the other solid is exact (nearest
// triangle, sign from the winding number). The pose is "colliding" when any
// point lies inside; queries whose smallest |distance| is under `margin`
// are near contact and skipped, since point sampling cannot resolve them.
#pragma once

#include <cstdint>
#include <vector>

#include "core/world/pair.h"
#include "core/world/workcell_layout.h"

namespace scn {

struct LabelCheckOptions {
  double point_spacing = 0.002;  // metres between surface samples (about)
  int max_points = 40000;        // per surface
  double margin = 0.005;         // near-contact band, metres
  // The workcell layout's table.
  double table_size_x = TableLayout().size_x_m, table_size_y = TableLayout().size_y_m;
  double table_thickness = TableLayout().thickness_m;
};

struct LabelCheckResult {
  int64_t queries = 0;       // examined
  int64_t near_contact = 0;  // skipped: |signed distance| < margin
  int64_t agree = 0;
  int64_t disagree = 0;
  std::vector<int64_t> disagreeing;  // query indices
};

// Checks `query_indices` of a pair whose scene_meshes_M is filled. Returns
// counts of agreement between pair.labels and the signed-distance test.
LabelCheckResult CheckLabels(const PairSample& pair, const std::vector<int64_t>& query_indices,
                             const LabelCheckOptions& options = LabelCheckOptions());

// Exact distance from p to triangle (a, b, c).
double PointTriangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace scn
