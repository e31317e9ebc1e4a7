// An episode recorded as an MCAP file with Foxglove schemas (protobuf), to
// be opened in Foxglove, Lichtblick or the project's viewer (viewer/):
//
//   /tf                    FrameTransforms: world -> base (the driver's X_WB),
//                          base -> every Panda frame by forward kinematics
//                          from each joint state read (link1..link8, hand,
//                          tcp, fingers; link0 is base), base -> camera at
//                          each depth frame
//   /robot/links           SceneUpdate (once): each link's mesh as a
//                          triangle list in its own frame
//   /camera/depth          RawImage 32FC1 (metres along the camera's z)
//   /perception/scene      PointCloud: everything perceived (table,
//                          background and objects)
//   /perception/objects    PointCloud: the objects' measured points
//   /perception/completed  PointCloud: the objects' inferred (completed) surface
//   /perception/target     PointCloud: the target's measured and inferred surface
//   /service/scene         PointCloud: the cloud last sent to the collision service
//   /planner/grasps        SceneUpdate: grasp candidates as arrows along the
//                          approach, the chosen one bold green
//   /planner/mppi          SceneUpdate: MPPI rollouts' TCP paths as line
//                          strips up to their first collision, the executed
//                          plan red
//   /planner/zone          SceneUpdate: the placement zone on the table
//   /planner/contacts      SceneUpdate: contacts a motion reported, spheres
//                          at the link's origin sized by depth
//   /planner/log           Log: every policy transition with its cause and detail
//   /sim/objects           SceneUpdate: true object boxes, only when the
//                          driver is a simulator that offers ground truth
// Every cloud and pose is in B ("base") unless its frame says otherwise;
// metres. Times: log time is when it was recorded (ns since the Unix
// epoch); publish time the driver's stamp where it has one.
//
// Recording never fails an episode: the first error is kept (logged once),
// later calls do nothing, and Close returns it. The recorder times itself,
// so that its cost can be stated beside the episode's wall time.
// Thread-safe (motion progress arrives on the motion's thread).
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/sim_control_client.h"
#include "core/planning/placement.h"
#include "core/record/mcap_writer.h"
#include "core/robot/link_geometry.h"
#include "planner/episode_observer.h"
#include "planner/mcap_protobuf.h"

namespace scn::planner {

struct RecorderOptions {
  std::string path;  // the .mcap file (created or truncated)
  Pose X_WB = Pose::Identity();
  planning::PlacementOptions placement;  // for the zone (and the table it defaults to)
  double joint_state_rate_hz = 30;       // transforms from motion progress, at most
  // Ground truth from a simulating driver (empty: a real cell, no /sim/).
  std::function<absl::StatusOr<client::SimGroundTruth>()> sim_truth;
};

class EpisodeRecorder : public EpisodeObserver {
 public:
  // Creates the file and writes the robot's link meshes. Internal when the
  // file cannot be made.
  static absl::StatusOr<std::unique_ptr<EpisodeRecorder>> Create(
      const RecorderOptions& options, const panda::LinkCollisionModel& links);
  ~EpisodeRecorder() override;

  void OnJointState(const client::RobotJointState& state) override;
  void OnPerception(const client::DepthFrame& frame,
                    const planning::Perception& perception) override;
  void OnDecision(const planning::RearrangementPolicy& policy,
                  const planning::PolicyCommand& command, const panda::JointVector& q) override;
  void OnMotion(const client::TrajectoryResult& result) override;
  // The scene cloud (n x 3 float in B) as it goes to the collision service.
  void OnSceneSent(const float* cloud_B, int64_t n);

  // Finishes the file; the first error of any call.
  absl::Status Close();
  // Seconds spent inside the recorder's calls (in all, and per kind of
  // call: "perception", "decision", ...), and the file's statistics.
  double seconds() const;
  std::map<std::string, double> seconds_by_call() const;
  record::McapWriterStats stats() const;

 private:
  EpisodeRecorder(const RecorderOptions& options, std::unique_ptr<record::McapWriter> writer);
  // Runs `body` under the lock, timed, unless an error came before.
  void Guarded(const char* what, const std::function<absl::Status()>& body);
  absl::Status WriteLinks(const panda::LinkCollisionModel& links);
  absl::Status WriteTransforms(const panda::JointVector& q, double opening, int64_t stamp_ns);
  absl::Status WriteSimTruth();

  RecorderOptions options_;
  std::unique_ptr<record::McapWriter> writer_;
  ProtobufChannels channels_;
  mutable std::mutex mu_;
  absl::Status error_;
  bool closed_ = false;
  double seconds_ = 0;
  std::map<std::string, double> seconds_by_call_;
  std::chrono::steady_clock::time_point last_state_{};
  Pose X_BC_ = Pose::Identity();
  bool have_camera_ = false;
  double table_z_ = 0;
  bool zone_written_ = false;
  bool had_contacts_ = false;
  size_t transitions_logged_ = 0;
  // The last perception's objects (for the target) and whether the
  // current grasp plans were drawn.
  std::vector<planning::ObservedObject> objects_;
  bool target_written_ = false;
  size_t grasp_plans_drawn_ = 0;
  Vec3 grasp_drawn_ = Vec3::Zero();
};

}  // namespace scn::planner
