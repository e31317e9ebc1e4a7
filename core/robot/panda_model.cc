#include "core/robot/panda_model.h"

#include <algorithm>

namespace scn::panda {

const char* LinkName(Link link) {
  static constexpr const char* kNames[kNumLinks] = {"link0", "link1",      "link2",      "link3",
                                                    "link4", "link5",      "link6",      "link7",
                                                    "hand",  "leftfinger", "rightfinger"};
  const int i = static_cast<int>(link);
  return (i >= 0 && i < kNumLinks) ? kNames[i] : "unknown";
}

const char* FrameName(Frame frame) {
  static constexpr const char* kNames[kNumFrames] = {"link1", "link2", "link3",      "link4",
                                                     "link5", "link6", "link7",      "link8",
                                                     "hand",  "tcp",   "leftfinger", "rightfinger"};
  const int i = static_cast<int>(frame);
  return (i >= 0 && i < kNumFrames) ? kNames[i] : "unknown";
}

int LinkFrameIndex(Link link) {
  switch (link) {
    case Link::kLink0:
      return -1;
    case Link::kHand:
      return static_cast<int>(Frame::kHand);
    case Link::kLeftFinger:
      return static_cast<int>(Frame::kLeftFinger);
    case Link::kRightFinger:
      return static_cast<int>(Frame::kRightFinger);
    default:
      return static_cast<int>(link) - 1;  // link1..link7 -> Frame::kLink1..kLink7
  }
}

bool WithinLimits(const double* q, double tol) {
  for (int i = 0; i < kNumJoints; ++i) {
    // Written so that NaN fails.
    if (!(q[i] >= kLowerLimits[i] - tol && q[i] <= kUpperLimits[i] + tol)) return false;
  }
  return true;
}

JointVector ClampToLimits(const JointVector& q) {
  JointVector out;
  for (int i = 0; i < kNumJoints; ++i) out[i] = std::clamp(q[i], kLowerLimits[i], kUpperLimits[i]);
  return out;
}

}  // namespace scn::panda
