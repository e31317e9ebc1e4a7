// SIMULATION ONLY: the given-grasps benchmark protocol on the planner's side
// (scn_planner --protocol given-grasps; core/planning/given_grasps.h). The
// paper's simulation hands its planner ground-truth grasps and the target's
// mask; here the simulated driver does: the objects are its segmentation
// masks (ObserveWithMasks) and each object's grasp candidates are sampled on
// its true mesh (SimControl.SimGraspHints). Everything else is the default
// protocol's: the table plane, robot removal and shape completion are
// perceived, and the policy's collision checker still judges every grasp,
// pre-grasp, reach and placement. A real driver has neither masks nor
// grasps: a planner on one runs the default (perception) protocol.
//
// Frames: W the simulator's world, B the robot base. Units: metres.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/robot_driver.h"
#include "client/sim_control_client.h"
#include "core/perception/perceive.h"
#include "planner/observe.h"

namespace scn::planner {

// The protocols scn_planner and scn_bench_rearrange know.
inline constexpr char kProtocolPerception[] = "perception";
inline constexpr char kProtocolGivenGrasps[] = "given-grasps";

struct GivenGraspsOptions {
  int grasps_per_object = 100;          // asked of the driver per object, [1, 1000]
  double opening = panda::kMaxOpening;  // the approach opening (m), as grasp selection's
  double pregrasp_offset = 0.1;         // m, as grasp selection's sampler
  uint64_t seed = 0;                    // mixed with each perception's index
};

// Where the grasps come from: SimControlClient::SimGraspHints in the
// process, a fake in tests.
using GraspHintSource = std::function<absl::StatusOr<std::vector<client::SimObjectGrasps>>(
    const client::SimGraspHintsRequest&)>;

class GivenGrasps {
 public:
  // X_WB: the robot base in the simulator's world (RobotInfo).
  GivenGrasps(GraspHintSource source, const Pose& X_WB, const GivenGraspsOptions& options);

  // The frame's observation under the protocol: ObserveWithMasks, then one
  // SimGraspHints call for every object seen (seeded once per episode, so
  // an object that has not moved keeps its grasps), the grasps in B on each
  // ObservedObject (given_grasps_B). `index`: the perception's number, for
  // the log. ObserveWithMasks' errors; the source's status.
  absl::StatusOr<Observation> Observe(const client::DepthFrame& frame,
                                      const CameraIntrinsics& intrinsics,
                                      const panda::LinkCollisionModel& links,
                                      const perception::PerceptionOptions& options, int index);

 private:
  GraspHintSource source_;
  Pose X_BW_;
  GivenGraspsOptions options_;
};

// scn_planner --protocol given-grasps: the protocol over the simulated
// driver at `target` (its SimControl service), the base pose from `robot`.
// FailedPrecondition for a driver that does not simulate (a real arm has
// neither masks nor true meshes); the connection's status.
absl::StatusOr<std::unique_ptr<GivenGrasps>> ConnectGivenGrasps(const client::RobotInfo& robot,
                                                                const std::string& target,
                                                                std::chrono::milliseconds deadline,
                                                                const GivenGraspsOptions& options);

}  // namespace scn::planner
