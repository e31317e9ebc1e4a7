// Self-collision of the Panda from the published self-collision capsules
// (kSelfCollisionCapsules): exact capsule-capsule distances, i.e. the
// distance between the capsules' segments minus both radii, over a fixed set
// of link pairs.
//
// Frames and units: configurations are joint angles in radians, row-major
// n x 7 double for batches; distances are metres between capsule surfaces
// (negative: penetration depth along the segments' closest points).
// Thread-safety: a checker is immutable after construction; all queries are
// const and may run concurrently. No query allocates.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "absl/status/statusor.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"

namespace scn::panda {

struct LinkPair {
  Link a;
  Link b;
};

struct SelfCollisionResult {
  // False when some joint is outside its limits; distances are still
  // computed for the configuration as given.
  bool within_limits = true;
  // True when some checked pair is closer than the margin.
  bool in_collision = false;
  // Smallest surface distance over the checked pairs (m) and that pair's
  // index into SelfCollisionChecker::pairs().
  double min_distance = std::numeric_limits<double>::infinity();
  int closest_pair = -1;
  // Bit k set: pairs()[k] is closer than the margin.
  uint64_t colliding_pairs = 0;

  // A configuration a planner may use: within limits and collision-free.
  bool valid() const { return within_limits && !in_collision; }
};

class SelfCollisionChecker {
 public:
  // The published capsules over DefaultPairs().
  SelfCollisionChecker();

  // The published capsules over `pairs`: each pair of two different links
  // that carry capsules (link0..link7, hand), at most 64 pairs.
  // InvalidArgument otherwise.
  static absl::StatusOr<SelfCollisionChecker> Create(std::vector<LinkPair> pairs);

  // Pairs of capsule-carrying links at least two joints apart along the
  // chain (link0..link7, hand; 28 pairs) less link1-link3 and link5-hand,
  // whose published capsules overlap in free configurations the arm reaches
  // (the reference's initial configuration; the zero configuration and any
  // with joint 6 near its lower limit): 26 pairs.
  static std::vector<LinkPair> DefaultPairs();

  const std::vector<LinkPair>& pairs() const { return pairs_; }
  // The capsules in their link frames.
  const std::vector<Capsule>& capsules() const { return capsules_; }

  // One configuration (7 joint angles). Collision means a surface distance
  // below `margin` (m; 0 means touching or overlapping).
  SelfCollisionResult Check(const JointVector& q, double margin = 0.0) const;
  // q: row-major n x 7; out: n results (caller-owned). Large batches run on
  // core/common's shared pool (parallel_for.h).
  void CheckBatch(const double* q, int64_t n, double margin, SelfCollisionResult* out) const;
  // The same from frames the caller already has (X_BF: n x kNumFrames, as
  // ForwardKinematicsBatch writes them; the fingers' frames are not read),
  // so a caller that placed the links needs no second forward kinematics.
  void CheckBatch(const double* q, const Pose* X_BF, int64_t n, double margin,
                  SelfCollisionResult* out) const;

  // Distance between two capsules' surfaces (m), both in the same frame.
  static double Distance(const Capsule& a, const Capsule& b);

 private:
  struct Entry {  // one capsule pair that belongs to a link pair
    int capsule_a;
    int capsule_b;
    int pair;
  };
  struct PairEntries {  // a link pair's capsule pairs, entries_[begin, end)
    int link_a;
    int link_b;
    int begin;
    int end;
  };
  // Bounding sphere of one link's capsules, in the link frame.
  struct Sphere {
    Vec3 center_L = Vec3::Zero();
    double radius = -1;  // < 0: the link has no capsules
    int frame = -1;      // FK frame index, -1 for the base
  };
  explicit SelfCollisionChecker(std::vector<LinkPair> pairs);
  void CheckOne(const double* q, double margin, SelfCollisionResult* out) const;
  void CheckFrames(const double* q, const Pose* X_BF, double margin,
                   SelfCollisionResult* out) const;

  std::vector<LinkPair> pairs_;
  std::vector<Capsule> capsules_;   // link frames
  std::vector<int> capsule_frame_;  // FK frame index, -1 for the base
  std::vector<Entry> entries_;
  // Pairs ordered nearest-first along the chain, so that the bound below
  // prunes most later pairs: a pair whose bounding spheres are farther apart
  // than both the margin and the smallest distance so far cannot change the
  // result and is skipped.
  std::vector<PairEntries> pair_entries_;
  std::vector<Sphere> spheres_;  // per Link
};

}  // namespace scn::panda
