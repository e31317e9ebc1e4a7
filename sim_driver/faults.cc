#include "sim_driver/faults.h"

#include <cstring>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/robot/panda_model.h"
#include "scn/robot/v1/robot_driver.pb.h"

namespace scn::sim_driver {

absl::StatusOr<InjectedFault> ParseInjectedFault(const std::string& name) {
  if (name.empty()) return InjectedFault::kNone;
  if (name == "depth-nan") return InjectedFault::kDepthNan;
  if (name == "depth-inf") return InjectedFault::kDepthInf;
  if (name == "depth-zero") return InjectedFault::kDepthZero;
  if (name == "depth-size") return InjectedFault::kDepthSize;
  if (name == "joint-limit") return InjectedFault::kJointLimit;
  return absl::InvalidArgumentError(absl::StrCat(
      "--inject-fault: unknown fault \"", name,
      "\" (depth-nan, depth-inf, depth-zero, depth-size, joint-limit)"));
}

void InjectIntoDepth(InjectedFault fault, pb::DepthFrame* frame) {
  if (frame->has_state()) InjectIntoJointState(fault, frame->mutable_state());
  const int w = frame->width(), h = frame->height();
  std::vector<float> depth(static_cast<size_t>(w) * h);
  if (frame->depth().size() != depth.size() * sizeof(float)) return;
  std::memcpy(depth.data(), frame->depth().data(), frame->depth().size());
  switch (fault) {
    case InjectedFault::kDepthNan:
    case InjectedFault::kDepthInf: {
      // A 20 x 20 block in the image centre, where the table is.
      const float bad = fault == InjectedFault::kDepthNan ? std::numeric_limits<float>::quiet_NaN()
                                                          : std::numeric_limits<float>::infinity();
      for (int v = h / 2 - 10; v < h / 2 + 10; ++v)
        for (int u = w / 2 - 10; u < w / 2 + 10; ++u)
          if (u >= 0 && v >= 0 && u < w && v < h) depth[static_cast<size_t>(v) * w + u] = bad;
      break;
    }
    case InjectedFault::kDepthZero:
      depth.assign(depth.size(), 0.0f);
      break;
    case InjectedFault::kDepthSize:
      if (h < 2) return;
      depth.resize(static_cast<size_t>(w) * (h - 1));
      frame->set_height(h - 1);
      frame->clear_sim_segments();
      break;
    default:
      return;
  }
  frame->set_depth(std::string(reinterpret_cast<const char*>(depth.data()),
                               depth.size() * sizeof(float)));
}

void InjectIntoJointState(InjectedFault fault, pb::JointState* state) {
  if (fault != InjectedFault::kJointLimit || state->q_size() < 1) return;
  state->set_q(0, panda::kUpperLimits[0] + 0.2);
}

}  // namespace scn::sim_driver
