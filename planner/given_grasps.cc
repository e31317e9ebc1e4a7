#include "planner/given_grasps.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/planning/given_grasps.h"
#include "spdlog/spdlog.h"

namespace scn::planner {

GivenGrasps::GivenGrasps(GraspHintSource source, const Pose& X_WB,
                         const GivenGraspsOptions& options)
    : source_(std::move(source)), X_BW_(X_WB.inverse()), options_(options) {}

absl::StatusOr<Observation> GivenGrasps::Observe(const client::DepthFrame& frame,
                                                 const CameraIntrinsics& intrinsics,
                                                 const panda::LinkCollisionModel& links,
                                                 const perception::PerceptionOptions& options,
                                                 int index) {
  SCN_ASSIGN_OR_RETURN(Observation obs, ObserveWithMasks(frame, intrinsics, links, options));
  if (obs.sim_object_ids.empty()) return obs;
  client::SimGraspHintsRequest request;
  request.object_ids = obs.sim_object_ids;
  request.grasps_per_object = options_.grasps_per_object;
  // One seed for the episode: an object that has not moved is given the
  // same grasps at every perception (and the driver answers from its cache).
  request.seed = options_.seed;
  request.opening = options_.opening;
  request.pregrasp_offset = options_.pregrasp_offset;
  SCN_ASSIGN_OR_RETURN(std::vector<client::SimObjectGrasps> hints, source_(request));
  if (hints.size() != obs.sim_object_ids.size()) {
    return absl::DataLossError(absl::StrCat("SimGraspHints: ", hints.size(), " answers for ",
                                            obs.sim_object_ids.size(), " objects"));
  }
  int total = 0;
  for (size_t k = 0; k < hints.size(); ++k) {
    if (hints[k].object_id != obs.sim_object_ids[k])
      return absl::DataLossError("SimGraspHints: answers out of the request's order");
    std::vector<planning::GivenGrasp> grasps_W;
    for (const client::SimGrasp& g : hints[k].grasps)
      grasps_W.push_back({g.X_WH, g.width, g.standoff, g.contact1_W, g.contact2_W});
    obs.perception.objects[k].given_grasps_B =
        planning::GivenGraspsInBase(grasps_W, X_BW_, options_.pregrasp_offset);
    total += static_cast<int>(grasps_W.size());
  }
  spdlog::info(
      "planner: perception {}, given-grasps protocol (simulation only): {} objects from "
      "masks, {} grasps on their true meshes",
      index, obs.sim_object_ids.size(), total);
  return obs;
}

absl::StatusOr<std::unique_ptr<GivenGrasps>> ConnectGivenGrasps(const client::RobotInfo& robot,
                                                                const std::string& target,
                                                                std::chrono::milliseconds deadline,
                                                                const GivenGraspsOptions& options) {
  if (!robot.simulated) {
    return absl::FailedPreconditionError(
        "--protocol given-grasps is simulation only: the driver does not simulate (no masks, no "
        "true meshes); run the default --protocol perception");
  }
  client::SimControlClientOptions sim;
  sim.target = target;
  sim.deadline = deadline;
  SCN_ASSIGN_OR_RETURN(std::unique_ptr<client::SimControlClient> control,
                       client::SimControlClient::Connect(sim));
  std::shared_ptr<client::SimControlClient> shared = std::move(control);
  GraspHintSource source = [shared](const client::SimGraspHintsRequest& request) {
    return shared->SimGraspHints(request);
  };
  return std::make_unique<GivenGrasps>(std::move(source), robot.X_WB, options);
}

}  // namespace scn::planner
