#include "core/engine/robot_checker.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "core/robot/kinematics.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "core/robot/self_collision.h"

namespace scn {
namespace {

using panda::kNumFrames;
using panda::kNumJoints;
using panda::kNumLearnedLinks;

bool FinitePose(const Pose& X) { return X.matrix().allFinite(); }

// The pose row of X_AC = X_AB * X_BC, written out: Eigen's general product
// of the two affine blocks was a seventh of a robot query's time.
inline void ComposeToRow12(const Pose& X_AB, const Pose& X_BC, float* row) {
  const auto& A = X_AB.matrix();
  const auto& B = X_BC.matrix();
  for (int r = 0; r < 3; ++r) {
    const double a0 = A(r, 0), a1 = A(r, 1), a2 = A(r, 2);
    for (int c = 0; c < 3; ++c)
      row[3 * r + c] = static_cast<float>(a0 * B(0, c) + a1 * B(1, c) + a2 * B(2, c));
    row[9 + r] = static_cast<float>(a0 * B(0, 3) + a1 * B(1, 3) + a2 * B(2, 3) + A(r, 3));
  }
}

// Reused per calling thread: FK frames for a large batch are megabytes, and
// fresh allocations of that size are slow under concurrency.
struct Scratch {
  std::vector<Pose> frames;
  std::vector<double> openings;
  std::vector<float> poses;
  std::vector<float> probabilities;
  std::vector<uint8_t> out_of_volume;
  std::vector<panda::SelfCollisionResult> self;
};
Scratch& ThreadScratch() {
  thread_local Scratch scratch;
  return scratch;
}

}  // namespace

absl::StatusOr<std::unique_ptr<RobotCollisionChecker>> RobotCollisionChecker::Create(
    std::shared_ptr<const CollisionChecker> checker, const panda::LinkCollisionModel& links,
    int points_per_link, uint64_t seed) {
  if (!checker) return absl::InvalidArgumentError("RobotCollisionChecker needs a checker");
  auto clouds = panda::SampleLinkPointClouds(links, points_per_link, seed);
  if (!clouds.ok()) return clouds.status();
  std::unique_ptr<RobotCollisionChecker> robot(new RobotCollisionChecker());
  for (const panda::LinkPointCloud& c : *clouds) {
    auto enc = checker->EncodeObject(c.points_L.data(), c.points_L.rows());
    if (!enc.ok())
      return absl::Status(enc.status().code(),
                          absl::StrFormat("encoding robot link %s: %s", panda::LinkName(c.link),
                                          enc.status().message()));
    robot->links_.push_back(*std::move(enc));
  }
  robot->checker_ = std::move(checker);
  robot->self_collision_ = std::make_unique<panda::SelfCollisionChecker>();
  robot->points_per_link_ = points_per_link;
  return robot;
}

RobotCollisionChecker::~RobotCollisionChecker() = default;

int RobotCollisionChecker::NumLinks(const RobotQuery& query) const {
  return kNumLearnedLinks + (query.attached ? 1 : 0);
}

std::vector<std::string> RobotCollisionChecker::LinkNames() {
  std::vector<std::string> names;
  for (panda::Link l : panda::kLearnedLinks) names.push_back(panda::LinkName(l));
  names.push_back("attached");
  return names;
}

std::string RobotCollisionChecker::LinkColumnName(int column) {
  static const std::vector<std::string>* names = new std::vector<std::string>(LinkNames());
  if (column >= 0 && column < static_cast<int>(names->size())) return (*names)[column];
  return "unknown link";
}

absl::Status RobotCollisionChecker::ValidateQuery(const RobotQuery& query) const {
  if (query.num_configs < 0) return absl::InvalidArgumentError("negative configuration count");
  if (query.num_configs > 0 && !query.joints)
    return absl::InvalidArgumentError("joints are missing");
  const int64_t max_rows = checker_->limits().max_poses_per_call;
  if (query.num_configs * NumLinks(query) > max_rows)
    return absl::ResourceExhaustedError(
        absl::StrFormat("%d configurations x %d links exceed the %d link poses allowed per call",
                        query.num_configs, NumLinks(query), max_rows));
  for (int64_t i = 0; i < query.num_configs * kNumJoints; ++i)
    if (!std::isfinite(query.joints[i]))
      return absl::InvalidArgumentError(
          absl::StrFormat("configuration %d: joint %d is NaN or infinite", i / kNumJoints,
                          i % kNumJoints + 1));
  if (query.num_openings != 0 && query.num_openings != 1 &&
      query.num_openings != query.num_configs)
    return absl::InvalidArgumentError(absl::StrFormat(
        "%d finger openings; give none, one, or one per configuration (%d)", query.num_openings,
        query.num_configs));
  if (query.num_openings > 0 && !query.openings)
    return absl::InvalidArgumentError("openings are missing");
  for (int64_t i = 0; i < query.num_openings; ++i) {
    const double w = query.openings[i];
    if (!(w >= 0.0 && w <= panda::kMaxOpening))
      return absl::InvalidArgumentError(absl::StrFormat(
          "configuration %d: finger opening %g m is outside [0, %g]", i, w, panda::kMaxOpening));
  }
  if (!FinitePose(query.X_MB)) return absl::InvalidArgumentError("X_MB is not finite");
  if (query.attached && !FinitePose(query.X_HO))
    return absl::InvalidArgumentError("X_HO is not finite");
  return absl::OkStatus();
}

void RobotCollisionChecker::LinkPoses(const RobotQuery& query, float* poses) const {
  Scratch& s = ThreadScratch();
  const int64_t Q = query.num_configs;
  if (static_cast<int64_t>(s.frames.size()) < Q * kNumFrames) s.frames.resize(Q * kNumFrames);
  s.openings.assign(Q, panda::kMaxOpening);
  for (int64_t i = 0; i < Q && query.num_openings > 0; ++i)
    s.openings[i] = query.openings[query.num_openings == 1 ? 0 : i];
  panda::ForwardKinematicsBatch(query.joints, s.openings.data(), Q, s.frames.data());
  LinkPosesFromFrames(query, s.frames.data(), Q, poses);
}

void RobotCollisionChecker::LinkPosesFromFrames(const RobotQuery& query, const Pose* X_BF_all,
                                                int64_t num_configs, float* poses) const {
  const int L = NumLinks(query);
  for (int64_t q = 0; q < num_configs; ++q) {
    const Pose* X_BF = X_BF_all + q * kNumFrames;
    float* row = poses + 12 * L * q;
    for (int l = 0; l < kNumLearnedLinks; ++l) {
      const int f = panda::LinkFrameIndex(panda::kLearnedLinks[l]);
      ComposeToRow12(query.X_MB, X_BF[f], row + 12 * l);
    }
    if (query.attached) {
      const Pose& X_BH = X_BF[static_cast<int>(panda::Frame::kHand)];
      ComposeToRow12(query.X_MB * X_BH, query.X_HO, row + 12 * kNumLearnedLinks);
    }
  }
}

void RobotCollisionChecker::ReduceLinks(int64_t num_configs, int num_links,
                                        const float* link_probabilities,
                                        const uint8_t* link_out_of_volume, float* probabilities,
                                        uint8_t* out_of_volume) {
  for (int64_t q = 0; q < num_configs; ++q) {
    float p = 0.f;
    bool any_in = false;
    for (int l = 0; l < num_links; ++l) {
      if (link_out_of_volume[q * num_links + l]) continue;
      any_in = true;
      p = std::max(p, link_probabilities[q * num_links + l]);
    }
    probabilities[q] = p;
    out_of_volume[q] = any_in ? 0 : 1;
  }
}

std::vector<const ObjectEncoding*> RobotCollisionChecker::LinkEncodings(
    const RobotQuery& query) const {
  std::vector<const ObjectEncoding*> links;
  for (const auto& e : links_) links.push_back(e.get());
  if (query.attached) links.push_back(query.attached);
  return links;
}

void RobotCollisionChecker::Summarize(const RobotQuery& query, const float* link_probabilities,
                                      const uint8_t* link_out_of_volume,
                                      RobotResult* result) const {
  const int64_t Q = query.num_configs;
  const int L = NumLinks(query);
  RobotResult& out = *result;
  out.probabilities.assign(Q, 0.f);
  out.out_of_volume.assign(Q, 1);
  out.self_collision.assign(Q, 0);
  out.within_limits.assign(Q, 1);
  ReduceLinks(Q, L, link_probabilities, link_out_of_volume, out.probabilities.data(),
              out.out_of_volume.data());
  out.num_links = 0;
  out.link_probabilities.clear();
  out.link_out_of_volume.clear();
  if (query.return_links) {
    out.num_links = L;
    out.link_probabilities.assign(link_probabilities, link_probabilities + Q * L);
    out.link_out_of_volume.assign(link_out_of_volume, link_out_of_volume + Q * L);
  }
  if (query.self_collision) {
    Scratch& s = ThreadScratch();
    if (static_cast<int64_t>(s.self.size()) < Q) s.self.resize(Q);
    self_collision_->CheckBatch(query.joints, Q, 0.0, s.self.data());
    for (int64_t q = 0; q < Q; ++q) {
      out.self_collision[q] = s.self[q].in_collision ? 1 : 0;
      out.within_limits[q] = s.self[q].within_limits ? 1 : 0;
    }
  } else {
    for (int64_t q = 0; q < Q; ++q)
      out.within_limits[q] = panda::WithinLimits(query.joints + q * kNumJoints) ? 1 : 0;
  }
}

absl::Status RobotCollisionChecker::Check(const SceneEncoding& scene, const RobotQuery& query,
                                          RobotResult* result) const {
  SCN_CHECK(result != nullptr);
  absl::Status st = ValidateQuery(query);
  if (!st.ok()) return st;
  Scratch& s = ThreadScratch();
  const int64_t rows = query.num_configs * NumLinks(query);
  if (static_cast<int64_t>(s.poses.size()) < 12 * rows) s.poses.resize(12 * rows);
  if (static_cast<int64_t>(s.probabilities.size()) < rows) {
    s.probabilities.resize(rows);
    s.out_of_volume.resize(rows);
  }
  LinkPoses(query, s.poses.data());
  const std::vector<const ObjectEncoding*> links = LinkEncodings(query);
  if (query.num_configs > 0) {
    st = checker_->ScoreLinks(scene, links.data(), static_cast<int>(links.size()), s.poses.data(),
                              query.num_configs, s.probabilities.data(), s.out_of_volume.data());
    if (!st.ok()) return st;
  }
  Summarize(query, s.probabilities.data(), s.out_of_volume.data(), result);
  return absl::OkStatus();
}

}  // namespace scn
