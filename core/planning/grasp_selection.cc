#include "core/planning/grasp_selection.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include "core/common/status.h"
#include "core/engine/collision_checker.h"
#include "core/engine/robot_checker.h"
#include "core/planning/given_grasps.h"
#include "core/planning/gripper.h"
#include "core/robot/panda_model.h"

namespace scn::planning {
namespace {

constexpr int kFirstGripperLink = 7;  // hand, leftfinger, rightfinger in kLearnedLinks

bool IsGripperLink(int link) { return link >= kFirstGripperLink && link < panda::kNumLearnedLinks; }

// What refused configuration c of an arm batch (GraspSelectionStats::
// arm_refused_by): the limits, the scene (the most probable link), or
// self-collision.
std::string RefusedBy(const RobotResult& r, size_t c, bool scene) {
  if (r.within_limits[c] == 0) return "limits";
  if (!scene) return "self";
  const int L = r.num_links;
  if (L <= 0 || r.link_probabilities.size() < (c + 1) * L) return "scene";
  int best = 0;
  for (int l = 1; l < L; ++l)
    if (r.link_probabilities[c * L + l] > r.link_probabilities[c * L + best]) best = l;
  return RobotCollisionChecker::LinkColumnName(best);
}

// The configurations' probabilities from link1..link7 alone (and a held
// object, after the learned links), the hand's and fingers' links set to 0
// (GripperLinksInArmCheck::kIgnored).
void WithoutGripperLinks(RobotResult* r) {
  const int L = r->num_links;
  if (L <= 0 || r->link_probabilities.size() != r->probabilities.size() * L) return;
  for (size_t c = 0; c < r->probabilities.size(); ++c) {
    float p = 0;
    for (int l = 0; l < L; ++l) {
      float& link = r->link_probabilities[c * L + l];
      if (IsGripperLink(l)) link = 0;
      p = std::max(p, link);
    }
    r->probabilities[c] = p;
  }
}

// Whether configuration c of an arm batch collides with the scene: its
// probability above arm_thr, or, with per-link answers and a separate
// threshold for the hand and fingers, a gripper link above gripper_thr or
// another above arm_thr.
bool SceneCollides(const RobotResult& r, size_t c, double arm_thr, double gripper_thr) {
  const int L = r.num_links;
  if (gripper_thr == arm_thr || L <= 0 || r.link_probabilities.size() != r.probabilities.size() * L)
    return r.probabilities[c] > arm_thr;
  for (int l = 0; l < L; ++l)
    if (r.link_probabilities[c * L + l] > (IsGripperLink(l) ? gripper_thr : arm_thr)) return true;
  return false;
}

// Step 2 on order[begin, end): IK pairs, the pre-grasp from q_now and the
// grasp from the pre-grasp solution, at most max_ik.
std::vector<GraspPlan> SolveIkPairs(const GraspSelectionOptions& o,
                                    const std::vector<CloudGrasp>& candidates,
                                    const std::vector<int64_t>& order, size_t begin, size_t end,
                                    const std::vector<double>& gripper_p,
                                    const panda::JointVector& q_now) {
  std::vector<GraspPlan> plans;
  const Pose X_HT = Gripper::X_HT();
  for (size_t j = begin; j < end; ++j) {
    if (static_cast<int>(plans.size()) >= o.max_ik) break;
    const int64_t i = order[j];
    const CloudGrasp& g = candidates[i];
    auto pre_ik = panda::SolveIk(g.X_BH_pregrasp * X_HT, q_now, o.ik);
    if (!pre_ik.ok()) continue;
    auto grasp_ik = panda::SolveIk(g.X_BH * X_HT, pre_ik->q, o.ik);
    if (!grasp_ik.ok()) continue;
    if ((grasp_ik->q - pre_ik->q).cwiseAbs().maxCoeff() >= o.max_joint_delta) continue;
    GraspPlan plan;
    plan.grasp = g;
    plan.q_pregrasp = pre_ik->q;
    plan.q_grasp = grasp_ik->q;
    plan.max_probability = plan.gripper_probability = gripper_p[i];
    plans.push_back(plan);
  }
  return plans;
}

// Step 3: the arm at both solutions of every plan, one batch; the plans that
// pass are scored and appended to *kept.
absl::Status CheckArm(const GraspSelectionOptions& o, const ConfigurationScorer& scorer,
                      const panda::JointVector& q_now, const std::vector<GraspPlan>& plans,
                      const std::function<double(const CloudGrasp&)>& shape_score,
                      GraspSelectionStats* stats, std::vector<GraspPlan>* kept) {
  if (plans.empty()) return absl::OkStatus();
  const double gripper_thr = o.gripper_threshold;
  const double arm_thr = o.configuration_threshold;
  std::vector<double> q(plans.size() * 2 * panda::kNumJoints);
  for (size_t k = 0; k < plans.size(); ++k) {
    std::copy(plans[k].q_grasp.data(), plans[k].q_grasp.data() + 7, &q[14 * k]);
    std::copy(plans[k].q_pregrasp.data(), plans[k].q_pregrasp.data() + 7, &q[14 * k + 7]);
  }
  ConfigurationQuery query;
  query.joints = q.data();
  query.num_configs = static_cast<int64_t>(2 * plans.size());
  query.openings = &o.sampler.opening;
  query.num_openings = 1;
  query.self_collision = true;
  query.return_links = true;  // which link decides, for the log
  RobotResult r;
  SCN_RETURN_IF_ERROR(scorer.ScoreConfigurations(query, &r));
  stats->configurations_scored += query.num_configs;
  if (o.gripper_links == GripperLinksInArmCheck::kIgnored) WithoutGripperLinks(&r);
  const double gripper_link_thr =
      o.gripper_links == GripperLinksInArmCheck::kGripperThreshold ? gripper_thr : arm_thr;
  for (size_t k = 0; k < plans.size(); ++k) {
    bool ok = true;
    for (size_t c = 2 * k; c < 2 * k + 2 && ok; ++c) {
      const bool scene = SceneCollides(r, c, arm_thr, gripper_link_thr);
      ok = !scene && r.within_limits[c] != 0 &&
           (r.self_collision.empty() || r.self_collision[c] == 0);
      if (!ok) ++stats->arm_refused_by[RefusedBy(r, c, scene)];
    }
    if (!ok) continue;
    GraspPlan plan = plans[k];
    plan.arm_probability = std::max(r.probabilities[2 * k], r.probabilities[2 * k + 1]);
    const int L = r.num_links;
    if (L > 0 && r.link_probabilities.size() == r.probabilities.size() * L) {
      float best = -1;
      for (size_t c = 2 * k; c < 2 * k + 2; ++c) {
        for (int l = 0; l < L; ++l) {
          if (r.link_probabilities[c * L + l] > best) {
            best = r.link_probabilities[c * L + l];
            plan.arm_link = l;
          }
        }
      }
    }
    plan.max_probability = std::max(plan.gripper_probability, plan.arm_probability);
    plan.score = o.probability_weight * plan.max_probability + shape_score(plan.grasp) +
                 o.joint_weight * (plan.q_pregrasp - q_now).norm() / M_PI;
    kept->push_back(plan);
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<GraspSelector> GraspSelector::Create(ConfigurationScorer& scorer,
                                                    const GraspSelectionOptions& options) {
  if (options.max_ik < 1 || options.max_ik_tries < 0 || options.ik_batches < 1 ||
      options.max_results < 1 || !(options.max_joint_delta > 0) || options.gripper_points < 16 ||
      options.approach_checks < 0 || options.approach_checks > 100 ||
      !(options.approach_threshold >= 0 && options.approach_threshold <= 1) ||
      !(options.probability_weight >= 0) ||
      !(options.gripper_pad >= 0 && options.gripper_pad <= 0.05)) {
    return absl::InvalidArgumentError(
        "GraspSelector: max_ik, ik_batches and max_results >= 1, max_ik_tries >= 0, "
        "max_joint_delta > 0, "
        "gripper_points >= 16, "
        "approach_checks in [0, 100], approach_threshold in [0, 1], probability_weight >= 0, "
        "gripper_pad in [0, 0.05] m");
  }
  SCN_RETURN_IF_ERROR(
      ValidateThreshold(options.gripper_threshold, "GraspSelector", "gripper_threshold"));
  SCN_RETURN_IF_ERROR(ValidateThreshold(options.configuration_threshold, "GraspSelector",
                                        "configuration_threshold"));
  SCN_ASSIGN_OR_RETURN(Gripper gripper, Gripper::Create(panda::LinkCollisionModel::BuiltIn(),
                                                        options.sampler.opening));
  GraspSelector s;
  s.options_ = options;
  s.gripper_cloud_H_ = SampleGripperCloud(gripper, options.gripper_points, /*seed=*/1);
  const PointCloud scored =
      options.gripper_pad > 0
          ? SampleGripperCloud(gripper, options.gripper_points, /*seed=*/1, options.gripper_pad)
          : s.gripper_cloud_H_;
  SCN_ASSIGN_OR_RETURN(s.gripper_, scorer.AddObject(scored.data(), scored.rows()));
  return s;
}

absl::StatusOr<std::vector<GraspPlan>> GraspSelector::Select(
    const ConfigurationScorer& scorer, const panda::JointVector& q_now, const TargetSurface& target,
    uint64_t seed, GraspSelectionStats* stats_out,
    const std::function<absl::Status()>& before_arm_check) const {
  if (!q_now.allFinite()) return absl::InvalidArgumentError("GraspSelector: q_now not finite");
  GraspSelectionStats stats;
  CloudGraspOptions sampler = options_.sampler;
  sampler.measured_points = target.n_measured;
  sampler.table_z = target.table_z;
  std::vector<CloudGrasp> candidates;
  if (target.given_candidates_B != nullptr) {
    candidates = KeepReachableFromAbove(*target.given_candidates_B, gripper_cloud_H_, sampler);
  } else {
    SCN_ASSIGN_OR_RETURN(
        candidates, SampleCloudGrasps(target.points_B, target.normals_B, target.n, gripper_cloud_H_,
                                      sampler, seed, &stats.sampler, &target.scene));
  }
  stats.candidates = static_cast<int>(candidates.size());
  const double gripper_thr = options_.gripper_threshold;
  const double cone = std::max(options_.sampler.friction_cone_deg * M_PI / 180, 1e-9);
  auto shape_score = [&](const CloudGrasp& g) {
    return options_.antipodal_weight * g.antipodal_angle / cone +
           options_.approach_weight * (1 + g.X_BH.linear()(2, 2)) / 2 +
           (g.inferred_contact ? options_.inferred_contact_weight : 0.0);
  };

  // 1. Gripper poses of every candidate, one batch: the grasp, the
  // pre-grasp and approach_checks poses evenly between them (the approach
  // is a straight line of the hand).
  const int64_t N = static_cast<int64_t>(candidates.size());
  const int64_t K = 2 + options_.approach_checks;  // poses per candidate
  std::vector<float> poses(static_cast<size_t>(12 * K * N));
  std::vector<float> p(K * N);
  std::vector<uint8_t> oov(K * N);
  for (int64_t i = 0; i < N; ++i) {
    const CloudGrasp& g = candidates[i];
    PoseToRow12(g.X_BH, &poses[12 * K * i]);
    PoseToRow12(g.X_BH_pregrasp, &poses[12 * (K * i + 1)]);
    for (int64_t k = 1; k <= options_.approach_checks; ++k) {
      const double f = static_cast<double>(k) / (options_.approach_checks + 1);
      Pose X = g.X_BH;
      X.translation() = (1 - f) * g.X_BH.translation() + f * g.X_BH_pregrasp.translation();
      PoseToRow12(X, &poses[12 * (K * i + 1 + k)]);
    }
  }
  if (N > 0)
    SCN_RETURN_IF_ERROR(
        scorer.ScoreObjectPoses(gripper_, poses.data(), K * N, p.data(), oov.data()));
  stats.poses_scored = K * N;
  std::vector<int64_t> order;
  std::vector<double> pre(N);
  std::vector<double> gripper_p(N);
  const double approach_thr =
      options_.approach_threshold > 0 ? options_.approach_threshold : gripper_thr;
  for (int64_t i = 0; i < N; ++i) {
    gripper_p[i] = *std::max_element(&p[K * i], &p[K * i] + K);
    if (p[K * i] > gripper_thr) continue;
    if (K > 1 && *std::max_element(&p[K * i + 1], &p[K * i] + K) > approach_thr) continue;
    pre[i] = options_.probability_weight * gripper_p[i] + shape_score(candidates[i]);
    order.push_back(i);
  }
  stats.gripper_free = static_cast<int>(order.size());
  const bool measured_first = options_.measured_contacts_first;
  std::stable_sort(order.begin(), order.end(), [&](int64_t a, int64_t b) {
    if (measured_first && candidates[a].inferred_contact != candidates[b].inferred_contact)
      return !candidates[a].inferred_contact;
    return pre[a] < pre[b];
  });
  // Batches of candidates down the ranking: one batch of max_ik (or, with
  // ik_until_pairs, one of every candidate until max_ik pairs) unless
  // ik_batches asks for more, and a later batch only when no plan of the
  // earlier ones survived the arm check.
  const int tries = !options_.ik_until_pairs    ? options_.max_ik
                    : options_.max_ik_tries > 0 ? options_.max_ik_tries
                                                : static_cast<int>(order.size());
  // The arm's scene once, for every batch (IK asks no scorer).
  if (before_arm_check) SCN_RETURN_IF_ERROR(before_arm_check());
  std::vector<GraspPlan> kept;
  size_t next = 0;
  for (int batch = 0; batch < options_.ik_batches && next < order.size() && kept.empty(); ++batch) {
    const size_t end = std::min(order.size(), next + static_cast<size_t>(tries));
    std::vector<GraspPlan> plans =
        SolveIkPairs(options_, candidates, order, next, end, gripper_p, q_now);
    next = end;
    stats.ik_pairs += static_cast<int>(plans.size());
    SCN_RETURN_IF_ERROR(CheckArm(options_, scorer, q_now, plans, shape_score, &stats, &kept));
  }
  stats.arm_free = static_cast<int>(kept.size());
  std::stable_sort(kept.begin(), kept.end(), [&](const GraspPlan& a, const GraspPlan& b) {
    if (measured_first && a.grasp.inferred_contact != b.grasp.inferred_contact)
      return !a.grasp.inferred_contact;
    return a.score < b.score;
  });
  if (static_cast<int>(kept.size()) > options_.max_results) kept.resize(options_.max_results);
  if (stats_out != nullptr) *stats_out = stats;
  return kept;
}

}  // namespace scn::planning
