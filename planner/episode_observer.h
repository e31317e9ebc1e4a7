// What an episode shows to an onlooker (the MCAP recorder, planner/
// recorder.h): every joint state it reads, every depth frame with what
// perception made of it, every policy decision, every motion's outcome.
// The episode calls these on its own thread (motion progress on the
// thread that runs the motion); an observer must not throw, block or
// change the episode: it has no way to report back.
#pragma once

#include "client/robot_driver.h"
#include "core/planning/rearrangement_policy.h"

namespace scn::planner {

class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  // A joint state read by the episode or reported while a motion runs.
  virtual void OnJointState(const client::RobotJointState& state) = 0;
  // A depth frame and the perception made from it (frames: B).
  virtual void OnPerception(const client::DepthFrame& frame,
                            const planning::Perception& perception) = 0;
  // After each policy call: the policy (its transitions, last MPPI call,
  // grasp plans) and the command it returned, from configuration q.
  virtual void OnDecision(const planning::RearrangementPolicy& policy,
                          const planning::PolicyCommand& command,
                          const panda::JointVector& q) = 0;
  // A trajectory's outcome (its contacts, in simulation).
  virtual void OnMotion(const client::TrajectoryResult& result) = 0;
};

}  // namespace scn::planner
