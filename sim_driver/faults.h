// Faults the simulated driver can inject into what it reports, so that the
// planner's refusal of bad driver data is tested against a real driver
// process (tests/faults). Off unless --inject-fault names one; a real driver
// has no such switch.
//
//   depth-nan    a block of depth pixels NaN (a broken depth pipeline)
//   depth-inf    the same with +infinity
//   depth-zero   every pixel 0 (a camera that returns nothing)
//   depth-size   one row short, consistent in itself (another camera mode)
//   joint-limit  joint 1 reported 0.2 rad past its upper limit (an encoder
//                fault), in every joint state the driver reports
#pragma once

#include <string>

#include "absl/status/statusor.h"

namespace scn::robot::v1 {
class DepthFrame;
class JointState;
}  // namespace scn::robot::v1

namespace scn::sim_driver {

namespace pb = ::scn::robot::v1;

enum class InjectedFault { kNone, kDepthNan, kDepthInf, kDepthZero, kDepthSize, kJointLimit };

// "" is kNone; InvalidArgument naming the choices for anything else.
absl::StatusOr<InjectedFault> ParseInjectedFault(const std::string& name);

// Applied to every reply that carries the data (no-ops for other faults).
void InjectIntoDepth(InjectedFault fault, pb::DepthFrame* frame);
void InjectIntoJointState(InjectedFault fault, pb::JointState* state);

}  // namespace scn::sim_driver
