// The robot query and its result: one set of types for the engine, the
// service and its client, so no layer copies them field by field. Plain data,
// no proto and no engine code, so the service's client can use them without
// linking the engine.
//
// A query is the configurations (RobotConfigurations, the same wherever it
// travels) plus two things each layer says its own way: where the robot base
// stands (the engine: X_MB in the checker's model frame; the service and its
// client: X_WB in the client's world) and which object rides in the hand (an
// encoding, a cached entry, an uploaded id).
//
// Frames: M the checker's model frame, W the client's world, B the robot
// base, H the hand, O the attached object's cloud frame. Units: radians and
// metres.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry/types.h"

namespace scn {

class ObjectEncoding;

// Q Panda configurations and what to compute for them. The arrays belong to
// the caller and must outlive the call they are passed to.
struct RobotConfigurations {
  const double* joints = nullptr;  // Q x 7, row-major, radians
  int64_t num_configs = 0;         // Q
  // Finger openings (m, each in [0, 0.08]): none (fully open), one for all
  // configurations, or Q.
  const double* openings = nullptr;
  int64_t num_openings = 0;
  Pose X_HO = Pose::Identity();  // the attached object in the hand, when one is attached
  bool self_collision = true;    // run the capsule self-collision check
  bool return_links = false;     // fill RobotResult::link_* (Q x L)
};

// The engine's query (RobotCollisionChecker): the configurations, the base in
// the checker's model frame and an optional attached object, an encoding made
// by the same checker and held rigidly in the hand at X_HO.
struct RobotQuery : RobotConfigurations {
  Pose X_MB = Pose::Identity();
  const ObjectEncoding* attached = nullptr;
};

// Scores per configuration (and per link when asked for). Pose queries fill
// probabilities and out_of_volume only, one value per pose.
struct RobotResult {
  // Q values: the largest link probability over the links inside the
  // checker's volume; out_of_volume = 1 (probability 0) when no link is.
  std::vector<float> probabilities;
  std::vector<uint8_t> out_of_volume;
  // Q values: self-collision (only with RobotConfigurations::self_collision)
  // and whether the configuration respects the joint limits (always).
  std::vector<uint8_t> self_collision;
  std::vector<uint8_t> within_limits;
  // With return_links: Q x num_links, configuration-major, in
  // RobotCollisionChecker::LinkNames() order (the attached object last when
  // present).
  int num_links = 0;
  std::vector<float> link_probabilities;
  std::vector<uint8_t> link_out_of_volume;
};

}  // namespace scn
