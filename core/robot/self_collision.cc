#include "core/robot/self_collision.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "core/common/parallel_for.h"
#include "core/common/status.h"
#include "core/robot/kinematics.h"

namespace scn::panda {
namespace {

constexpr int64_t kParallelMinBatch = 1024;

// Squared distance between segments p0-p1 and q0-q1 (closest points by
// minimising |p0 + s d1 - q0 - t d2|^2 over s, t in [0, 1]: the unconstrained
// minimum, then clamped, re-solving for the other parameter after a clamp).
double SegmentSegmentDistanceSquared(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                     const Vec3& q1) {
  constexpr double kEps = 1e-18;
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= kEps && e <= kEps) {
    return r.squaredNorm();
  }
  if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;  // >= 0; 0 for parallel segments
      s = denom > kEps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (r + s * d1 - t * d2).squaredNorm();
}

bool HasCapsules(Link link) {
  for (const CapsuleSpec& spec : kSelfCollisionCapsules) {
    if (spec.link == link) return true;
  }
  return false;
}

// Chain position of a capsule-carrying link: link0..link7 -> 0..7, hand -> 8.
int ChainIndex(Link link) { return static_cast<int>(link); }

}  // namespace

std::vector<LinkPair> SelfCollisionChecker::DefaultPairs() {
  std::vector<LinkPair> pairs;
  const Link bodies[] = {Link::kLink0, Link::kLink1, Link::kLink2, Link::kLink3, Link::kLink4,
                         Link::kLink5, Link::kLink6, Link::kLink7, Link::kHand};
  for (Link a : bodies) {
    for (Link b : bodies) {
      if (ChainIndex(b) - ChainIndex(a) < 2) continue;
      // The published capsules overlap for these pairs in configurations
      // the arm reaches without contact: link1-link3 at the reference's
      // initial configuration (and in a quarter of random in-limit ones: the
      // link1 capsule reaches up around the shoulder), link5-hand whenever
      // joint 6 is within about 0.5 rad of its lower limit, including the
      // zero configuration.
      if ((a == Link::kLink1 && b == Link::kLink3) || (a == Link::kLink5 && b == Link::kHand)) {
        continue;
      }
      pairs.push_back({a, b});
    }
  }
  return pairs;
}

SelfCollisionChecker::SelfCollisionChecker() : SelfCollisionChecker(DefaultPairs()) {}

absl::StatusOr<SelfCollisionChecker> SelfCollisionChecker::Create(std::vector<LinkPair> pairs) {
  if (pairs.size() > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("SelfCollisionChecker: at most 64 pairs, got ", pairs.size()));
  }
  for (const LinkPair& p : pairs) {
    if (p.a == p.b || !HasCapsules(p.a) || !HasCapsules(p.b)) {
      return absl::InvalidArgumentError(
          absl::StrCat("SelfCollisionChecker: invalid pair ", LinkName(p.a), "-", LinkName(p.b)));
    }
  }
  return SelfCollisionChecker(std::move(pairs));
}

SelfCollisionChecker::SelfCollisionChecker(std::vector<LinkPair> pairs) : pairs_(std::move(pairs)) {
  SCN_CHECK(pairs_.size() <= 64);
  std::vector<Link> capsule_link;
  for (const CapsuleSpec& spec : kSelfCollisionCapsules) {
    const Eigen::AngleAxisd yaw(spec.frame_yaw, Vec3::UnitZ());
    const Vec3 centre(spec.center[0], spec.center[1], spec.center[2]);
    const Vec3 axis(spec.axis[0], spec.axis[1], spec.axis[2]);
    Capsule c;
    c.p0_L = yaw * (centre - 0.5 * spec.length * axis);
    c.p1_L = yaw * (centre + 0.5 * spec.length * axis);
    c.radius = spec.radius;
    capsules_.push_back(c);
    capsule_frame_.push_back(LinkFrameIndex(spec.link));
    capsule_link.push_back(spec.link);
  }
  // Bounding spheres per link.
  spheres_.assign(kNumLinks, Sphere{});
  for (int l = 0; l < kNumLinks; ++l) {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int i = 0; i < static_cast<int>(capsules_.size()); ++i) {
      if (static_cast<int>(capsule_link[i]) != l) continue;
      lo = lo.cwiseMin(capsules_[i].p0_L).cwiseMin(capsules_[i].p1_L);
      hi = hi.cwiseMax(capsules_[i].p0_L).cwiseMax(capsules_[i].p1_L);
    }
    if (!(lo.array() <= hi.array()).all()) continue;
    Sphere& s = spheres_[l];
    s.center_L = 0.5 * (lo + hi);
    s.radius = 0;
    s.frame = LinkFrameIndex(static_cast<Link>(l));
    for (int i = 0; i < static_cast<int>(capsules_.size()); ++i) {
      if (static_cast<int>(capsule_link[i]) != l) continue;
      s.radius = std::max(s.radius, std::max((capsules_[i].p0_L - s.center_L).norm(),
                                             (capsules_[i].p1_L - s.center_L).norm()) +
                                        capsules_[i].radius);
    }
  }
  // Entries grouped by pair, pairs nearest-first along the chain.
  std::vector<int> order(pairs_.size());
  for (int k = 0; k < static_cast<int>(order.size()); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [this](int x, int y) {
    return ChainIndex(pairs_[x].b) - ChainIndex(pairs_[x].a) <
           ChainIndex(pairs_[y].b) - ChainIndex(pairs_[y].a);
  });
  for (int k : order) {
    PairEntries pe{static_cast<int>(pairs_[k].a), static_cast<int>(pairs_[k].b),
                   static_cast<int>(entries_.size()), 0};
    for (int i = 0; i < static_cast<int>(capsules_.size()); ++i) {
      if (capsule_link[i] != pairs_[k].a) continue;
      for (int j = 0; j < static_cast<int>(capsules_.size()); ++j) {
        if (capsule_link[j] == pairs_[k].b) entries_.push_back({i, j, k});
      }
    }
    pe.end = static_cast<int>(entries_.size());
    pair_entries_.push_back(pe);
  }
}

double SelfCollisionChecker::Distance(const Capsule& a, const Capsule& b) {
  return std::sqrt(SegmentSegmentDistanceSquared(a.p0_L, a.p1_L, b.p0_L, b.p1_L)) - a.radius -
         b.radius;
}

void SelfCollisionChecker::CheckOne(const double* q, double margin,
                                    SelfCollisionResult* out) const {
  Pose X_BF[kNumFrames];
  ForwardKinematics(q, 0.0, X_BF);
  CheckFrames(q, X_BF, margin, out);
}

void SelfCollisionChecker::CheckFrames(const double* q, const Pose* X_BF, double margin,
                                       SelfCollisionResult* out) const {
  constexpr int kMaxCapsules = kNumSelfCollisionCapsules;
  Vec3 p0_B[kMaxCapsules], p1_B[kMaxCapsules];
  const int num_capsules = static_cast<int>(capsules_.size());
  for (int i = 0; i < num_capsules; ++i) {
    const int f = capsule_frame_[i];
    if (f < 0) {
      p0_B[i] = capsules_[i].p0_L;
      p1_B[i] = capsules_[i].p1_L;
    } else {
      p0_B[i] = X_BF[f] * capsules_[i].p0_L;
      p1_B[i] = X_BF[f] * capsules_[i].p1_L;
    }
  }
  Vec3 sphere_B[kNumLinks];
  for (int l = 0; l < kNumLinks; ++l) {
    const Sphere& s = spheres_[l];
    if (s.radius < 0) continue;
    sphere_B[l] = s.frame < 0 ? s.center_L : Vec3(X_BF[s.frame] * s.center_L);
  }
  SelfCollisionResult result;
  result.within_limits = WithinLimits(q);
  for (const PairEntries& pe : pair_entries_) {
    const double bound = (sphere_B[pe.link_a] - sphere_B[pe.link_b]).norm() -
                         spheres_[pe.link_a].radius - spheres_[pe.link_b].radius;
    if (bound >= margin && bound >= result.min_distance) continue;
    for (int k = pe.begin; k < pe.end; ++k) {
      const Entry& e = entries_[k];
      const double d =
          std::sqrt(SegmentSegmentDistanceSquared(p0_B[e.capsule_a], p1_B[e.capsule_a],
                                                  p0_B[e.capsule_b], p1_B[e.capsule_b])) -
          capsules_[e.capsule_a].radius - capsules_[e.capsule_b].radius;
      if (d < result.min_distance) {
        result.min_distance = d;
        result.closest_pair = e.pair;
      }
      if (d < margin) result.colliding_pairs |= uint64_t{1} << e.pair;
    }
  }
  result.in_collision = result.colliding_pairs != 0;
  *out = result;
}

SelfCollisionResult SelfCollisionChecker::Check(const JointVector& q, double margin) const {
  SelfCollisionResult result;
  CheckOne(q.data(), margin, &result);
  return result;
}

void SelfCollisionChecker::CheckBatch(const double* q, int64_t n, double margin,
                                      SelfCollisionResult* out) const {
  // Below kParallelMinBatch one chunk on the calling thread; above, about
  // four chunks a thread of core/common's shared pool.
  const int64_t grain = n < kParallelMinBatch ? n : GrainFor(n, 0, kParallelMinBatch / 4);
  ParallelFor(n, grain, 0, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) CheckOne(q + i * kNumJoints, margin, out + i);
  });
}

void SelfCollisionChecker::CheckBatch(const double* q, const Pose* X_BF, int64_t n, double margin,
                                      SelfCollisionResult* out) const {
  const int64_t grain = n < kParallelMinBatch ? n : GrainFor(n, 0, kParallelMinBatch / 4);
  ParallelFor(n, grain, 0, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i)
      CheckFrames(q + i * kNumJoints, X_BF + i * kNumFrames, margin, out + i);
  });
}

}  // namespace scn::panda
