// Grasp selection on a target's observed cloud: antipodal candidates
// (cloud_grasps.h; SIMULATION ONLY, the given-grasps protocol's instead,
// given_grasps.h), then, in order,
//  1. the gripper (hand and fingers at the approach opening, one object
//     known to the scorer) at every grasp, pre-grasp and approach_checks
//     poses between them on the approach line, (2 + approach_checks) N
//     poses in ONE ScoreObjectPoses call; all must score <= the threshold;
//  2. the max_ik best survivors by the pre-score below get IK: the
//     pre-grasp's TCP from the current configuration, the grasp's from the
//     pre-grasp solution (so the approach is a short joint-space line); the
//     pair is kept when every joint differs by less than max_joint_delta;
//  3. both solutions of every pair, 2K configurations in ONE
//     ScoreConfigurations call (arm, hand and fingers, self-collision on):
//     both must be free, self-collision-free and within the limits;
//     when no plan is left, 2 and 3 again on the next max_ik down the
//     ranking, up to ik_batches batches.
// We check the gripper as an object pose rather than as hand-only robot
// configurations because a pose query needs no IK: the cheap pose batch
// prunes the candidates before the costly IK, and the arm batch then checks
// what the pose batch could not (the arm, self-collision).
//
// Score (lower is better), documented and weighted by the options:
//   probability_weight * p_max              the largest probability (gripper poses, arm)
// + antipodal_weight * angle / cone         antipodal quality (0 ideal)
// + approach_weight * (1 + approach_z) / 2  0 for a top-down approach
// + joint_weight * |q_pregrasp - q_now| / pi
// (the pre-score is the same without the arm's probabilities and the
// joint term).
//
// Frames: B the robot base, H the hand (gripper.h). Units: metres, radians.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/planning/cloud_grasps.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/thresholds.h"
#include "core/robot/ik.h"

namespace scn::planning {

enum class GripperLinksInArmCheck { kArmThreshold, kGripperThreshold, kIgnored };

struct GraspSelectionOptions {
  CloudGraspOptions sampler;
  int max_ik = 50;                // candidates given to IK
  // With ik_until_pairs, IK goes on down the ranking until max_ik pairs
  // are found (or max_ik_tries candidates were tried, 0: all): where the
  // best max_ik are out of reach, the next ones are tried instead of none.
  bool ik_until_pairs = false;
  int max_ik_tries = 0;
  // Batches of IK (the max_ik best, or with ik_until_pairs the tries
  // above) tried down the ranking, the next only when no plan of the ones
  // before passed the arm check: 1 is the best batch alone. Unlike
  // ik_until_pairs this changes nothing where the first batch has a plan;
  // it answers a target whose best grasps are all out of reach or refused.
  // 4 placed more or as many for every checker on the choosing and
  // confirming sets (docs/benchmarks.md, "IK batches down the ranking").
  int ik_batches = 4;
  double max_joint_delta = 0.25;  // rad, grasp vs pre-grasp, every joint
  int max_results = 10;           // plans returned at most
  // Below the threshold a probability says "free", and a learned checker's
  // lowest ones lie where the target's own points were taken out of the
  // scene: grasps whose fingers sweep through the target. Weight 0 ranks
  // by the grasp's shape and reach alone, the checks only filtering.
  double probability_weight = 1.0;
  double antipodal_weight = 0.5;
  double approach_weight = 0.5;
  double joint_weight = 0.2;
  // Added to the score of a grasp with a contact on the inferred surface
  // (shape completion's guess of the unseen side): the benchmark's missed
  // grasps were mostly such contacts landing off the friction cone.
  double inferred_contact_weight = 0.5;
  // Rank every grasp with both contacts measured before any with an
  // inferred one (then by score): with fused views most grasps close on two
  // measured faces, and a guess should not outrank one of them.
  bool measured_contacts_first = false;
  // Threshold of the gripper-pose check (step 1) and of the arm check at
  // both solutions (step 3, a robot configuration query like MPPI's), both
  // in (0, 1]: Thresholds::gripper_pose and ::configuration of
  // ResolveThresholds (core/planning/thresholds.h). Unset: Create refuses.
  double gripper_threshold = kUnsetThreshold;
  double configuration_threshold = kUnsetThreshold;
  int gripper_points = 1024;  // gripper cloud size for the scorer and the table test
  // Clearance (m) asked of the gripper-pose check: the cloud given to the
  // scorer is the gripper grown by it (SampleGripperCloud's pad_m), so a
  // pose passes only with that much room to the scene. The table test and
  // the sampler keep the exact gripper.
  double gripper_pad = 0;
  // Gripper poses checked between the pre-grasp and the grasp: the
  // approach passes the target's neighbours closest, and nothing else
  // checks it against them.
  int approach_checks = 2;
  // Threshold of the approach's poses in step 1 (the pre-grasp and the
  // approach_checks poses; the grasp pose keeps gripper_threshold): 0 uses
  // gripper_threshold for all. The fingers pass the neighbours closest on
  // the way in, where a checker that misses them touches the scene.
  double approach_threshold = 0;
  // How the arm check (step 3) judges the hand and finger links. At both
  // solutions they stand where step 1 just checked the gripper (hand and
  // fingers as one body, the same poses to the IK's tolerance), so their
  // answer is that question asked again of another query cloud:
  // kArmThreshold judges them with the rest of the arm at
  // configuration_threshold; kGripperThreshold at gripper_threshold, the
  // gripper question's operating point (link1..link7 and a held object
  // stay at configuration_threshold); kIgnored leaves them to step 1.
  // Self-collision and the limits count in every mode.
  GripperLinksInArmCheck gripper_links = GripperLinksInArmCheck::kArmThreshold;
  panda::IkOptions ik = [] {
    panda::IkOptions o;
    o.max_restarts = 20;  // a pose the seed cannot reach is usually not worth 200 restarts here
    return o;
  }();
};

// The target as grasp selection sees it (rows n x 3 float in B).
struct TargetSurface {
  const float* points_B = nullptr;
  const float* normals_B = nullptr;
  int64_t n = 0;
  // The first n_measured rows are measured points, the rest an inferred
  // surface (CloudGraspOptions::measured_points); n_measured = n when
  // everything was measured.
  int64_t n_measured = 0;
  // The table plane's height in B (the perceived plane): the gripper's
  // clearance is tested against it exactly.
  double table_z = 0;
  // SIMULATION ONLY (the given-grasps protocol, given_grasps.h): candidates
  // handed over by the harness replace the cloud sampler's. The sampler's
  // geometric rules still drop those from below or below the table plane
  // (KeepReachableFromAbove), and every check below runs on the rest.
  const std::vector<CloudGrasp>* given_candidates_B = nullptr;
  // The scene around it, without the target and the table, for the
  // sampler's closing_clear_of_scene; none: not tested.
  ScenePoints scene;
};

struct GraspPlan {
  CloudGrasp grasp;
  panda::JointVector q_grasp = panda::JointVector::Zero();
  panda::JointVector q_pregrasp = panda::JointVector::Zero();
  double max_probability = 0;      // the largest of the two below
  double gripper_probability = 0;  // largest over the gripper poses checked
  double arm_probability = 0;      // largest of the arm at both solutions
  // The link that gave it (a RobotCollisionChecker::LinkNames() index);
  // -1 when the scorer gave no link probabilities.
  int arm_link = -1;
  double score = 0;
};

struct GraspSelectionStats {
  int candidates = 0;    // from the sampler
  CloudGraspStats sampler;  // where its tries went (the cloud sampler's; none for given grasps)
  int gripper_free = 0;  // after the pose batch
  int ik_pairs = 0;      // pairs with close IK solutions
  int arm_free = 0;      // after the configuration batch
  // IK pairs refused by the configuration batch, by what decided at the
  // first refused configuration of the pair: the most probable link's name
  // (RobotCollisionChecker::LinkColumnName: "attached" for a held object),
  // "self" or "limits".
  std::map<std::string, int> arm_refused_by;
  int64_t poses_scored = 0;
  int64_t configurations_scored = 0;
};

class GraspSelector {
 public:
  // Registers the gripper at options.sampler.opening with `scorer`.
  // InvalidArgument for bad options; the scorer's status.
  static absl::StatusOr<GraspSelector> Create(ConfigurationScorer& scorer,
                                              const GraspSelectionOptions& options = {});

  // Plans sorted by score (best first), at most max_results; empty when
  // none survives. The scene must be set on the scorer (without the target).
  // before_arm_check, when given, runs between the gripper-pose batch and
  // the arm batch: a caller that scored the gripper against another scene
  // (the target in it) sets the arm's scene there; its error is returned.
  absl::StatusOr<std::vector<GraspPlan>> Select(
      const ConfigurationScorer& scorer, const panda::JointVector& q_now,
      const TargetSurface& target, uint64_t seed, GraspSelectionStats* stats = nullptr,
      const std::function<absl::Status()>& before_arm_check = nullptr) const;

  const ObjectHandle& gripper() const { return gripper_; }
  const GraspSelectionOptions& options() const { return options_; }

 private:
  GraspSelector() = default;
  GraspSelectionOptions options_;
  PointCloud gripper_cloud_H_;  // exact
  ObjectHandle gripper_;        // the scorer's cloud: grown by gripper_pad
};

}  // namespace scn::planning
