// The Franka Emika Panda (FER) as compiled-in facts: joint origins, limits,
// hand and finger geometry, the published self-collision capsules and finger
// collision boxes. Nothing here reads a file at run time.
//
// Frames: B is the robot base (link0). X_BL is the pose of link L in B.
// Units: metres and radians throughout. Joint i (1..7) rotates about the z
// axis of its own link frame, which sits at the joint origin transform
// (xyz, then rpy in the URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)) from
// the parent link frame.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace scn::panda {

inline constexpr int kNumJoints = 7;
using JointVector = Eigen::Matrix<double, kNumJoints, 1>;

// Joint origin of joint i+1 in the frame of link i (franka_description).
struct JointOrigin {
  double xyz[3];
  double rpy[3];
};
inline constexpr double kHalfPi = 1.570796326794897;
inline constexpr double kQuarterPi = 0.7853981633974483;
inline constexpr double kPi = 3.141592653589793;
inline constexpr JointOrigin kJointOrigins[kNumJoints] = {
    {{0, 0, 0.333}, {0, 0, 0}},
    {{0, 0, 0}, {-kHalfPi, 0, 0}},
    {{0, -0.316, 0}, {kHalfPi, 0, 0}},
    {{0.0825, 0, 0}, {kHalfPi, 0, 0}},
    {{-0.0825, 0.384, 0}, {-kHalfPi, 0, 0}},
    {{0, 0, 0}, {kHalfPi, 0, 0}},
    {{0.088, 0, 0}, {kHalfPi, 0, 0}},
};

// Position limits (rad) and velocity limits (rad/s), joints 1..7.
inline constexpr double kLowerLimits[kNumJoints] = {-2.8973, -1.7628, -2.8973, -3.0718,
                                                    -2.8973, -0.0175, -2.8973};
inline constexpr double kUpperLimits[kNumJoints] = {2.8973, 1.7628, 2.8973, -0.0698,
                                                    2.8973, 3.7525, 2.8973};
inline constexpr double kVelocityLimits[kNumJoints] = {2.1750, 2.1750, 2.1750, 2.1750,
                                                       2.6100, 2.6100, 2.6100};

// Flange (link8): kFlangeOffset along z of link7, no rotation.
inline constexpr double kFlangeOffset = 0.107;
// Hand: on link8, rotated by kHandYaw about z, no offset.
inline constexpr double kHandYaw = -kQuarterPi;
// Tool centre point: kTcpOffset along z of the hand.
inline constexpr double kTcpOffset = 0.1034;
// Fingers: prismatic along the hand's y axis from (0, 0, kFingerOriginZ) in
// the hand frame; each finger travels opening / 2. The right finger frame is
// the left finger frame's mirror: rotated by pi about the hand z axis.
inline constexpr double kFingerOriginZ = 0.0584;
inline constexpr double kMaxOpening = 0.08;  // total, both fingers

// The reference implementation's initial configuration (rad).
inline constexpr double kInitialConfiguration[kNumJoints] = {-1.2215, -1.5416, -0.3666, -2.2358,
                                                             0.5335,  1.0491,  -0.1469};

// Frames produced by forward kinematics, in output order.
enum class Frame : int {
  kLink1 = 0,
  kLink2,
  kLink3,
  kLink4,
  kLink5,
  kLink6,
  kLink7,
  kLink8,  // the flange
  kHand,
  kTcp,
  kLeftFinger,
  kRightFinger,
};
inline constexpr int kNumFrames = 12;

// Rigid bodies of the arm. link0 is the base itself (X_BL = identity); link8
// carries no geometry and is merged into the hand.
enum class Link : int {
  kLink0 = 0,
  kLink1,
  kLink2,
  kLink3,
  kLink4,
  kLink5,
  kLink6,
  kLink7,
  kHand,
  kLeftFinger,
  kRightFinger,
};
inline constexpr int kNumLinks = 11;

// The links the learned checker encodes, in its order (link1..link7, hand,
// left finger, right finger).
inline constexpr int kNumLearnedLinks = 10;
inline constexpr Link kLearnedLinks[kNumLearnedLinks] = {
    Link::kLink1, Link::kLink2, Link::kLink3, Link::kLink4,      Link::kLink5,
    Link::kLink6, Link::kLink7, Link::kHand,  Link::kLeftFinger, Link::kRightFinger};

// "link0" ... "link7", "hand", "leftfinger", "rightfinger".
const char* LinkName(Link link);
// "link1" ... "link8", "hand", "tcp", "leftfinger", "rightfinger".
const char* FrameName(Frame frame);
// The forward-kinematics frame that carries `link`, or -1 for link0 (the base).
int LinkFrameIndex(Link link);

// A published self-collision capsule (franka_description), exactly as given:
// centre and unit axis in a frame that is the link frame rotated by
// `frame_yaw` about z, radius and cylinder length (caps excluded).
struct CapsuleSpec {
  Link link;
  double center[3];
  double axis[3];
  double radius;
  double length;
  double frame_yaw;
};
inline constexpr CapsuleSpec kSelfCollisionCapsules[] = {
    {Link::kLink0, {-0.075, 0, 0.06}, {1, 0, 0}, 0.06, 0.03, 0},
    {Link::kLink1, {0, 0, -0.1915}, {0, 0, 1}, 0.06, 0.283, 0},
    {Link::kLink2, {0, 0, 0}, {0, 0, 1}, 0.06, 0.12, 0},
    {Link::kLink3, {0, 0, -0.145}, {0, 0, 1}, 0.06, 0.15, 0},
    {Link::kLink4, {0, 0, 0}, {0, 0, 1}, 0.06, 0.12, 0},
    {Link::kLink5, {0, 0, -0.26}, {0, 0, 1}, 0.06, 0.10, 0},
    {Link::kLink5, {0, 0.08, -0.13}, {0, 0, 1}, 0.025, 0.14, 0},
    {Link::kLink6, {0, 0, -0.03}, {0, 0, 1}, 0.05, 0.08, 0},
    {Link::kLink7, {0, 0, 0.01}, {0, 0, 1}, 0.04, 0.14, kQuarterPi},
    {Link::kLink7, {0.06, 0, 0.082}, {1, 0, 0}, 0.03, 0.01, kQuarterPi},
    {Link::kHand, {0, 0, 0.04}, {0, 1, 0}, 0.04, 0.10, 0},
    {Link::kHand, {0, 0, 0.10}, {0, 1, 0}, 0.02, 0.10, 0},
};
inline constexpr int kNumSelfCollisionCapsules =
    sizeof(kSelfCollisionCapsules) / sizeof(kSelfCollisionCapsules[0]);

// Scene-collision capsules of the built-in link model: segment endpoints in
// the link frame and radius. The published self-collision capsules are
// placed for self-collision between non-adjacent links and do not follow the
// link boundaries (vertices of franka_description's coarse collision meshes
// lie up to 14 cm outside them), so these were fitted to those meshes
// instead: 1 to 3 capsules per link, minimising the union's volume, with
// every mesh vertex at most 1 mm and every surface point at most 2 mm outside
// the union. The union's volume is 1.3 to 1.9 times the mesh's (the excess
// is the margin that rounding a flat-ended link into capsules costs).
struct SegmentCapsuleSpec {
  Link link;
  double p0[3];
  double p1[3];
  double radius;
};
inline constexpr SegmentCapsuleSpec kLinkCollisionCapsules[] = {
    {Link::kLink0, {-0.023, -0.004, 0.032}, {-0.024, 0.004, 0.033}, 0.099},
    {Link::kLink0, {-0.003, 0, 0.104}, {-0.047, -0.005, 0.031}, 0.068},
    {Link::kLink0, {-0.099, 0.025, 0.015}, {-0.1, -0.023, 0.013}, 0.057},
    {Link::kLink1, {0, -0.052, -0.004}, {0, -0.045, -0.028}, 0.078},
    {Link::kLink1, {0, -0.03, -0.07}, {0, 0, -0.149}, 0.07},
    {Link::kLink2, {0, -0.157, 0}, {-0.003, -0.112, 0.016}, 0.066},
    {Link::kLink2, {0, -0.002, 0.039}, {0, -0.095, 0.025}, 0.068},
    {Link::kLink2, {0, 0, 0.075}, {0, -0.065, 0.048}, 0.057},
    {Link::kLink3, {0, 0, -0.081}, {0.078, 0.039, -0.006}, 0.068},
    {Link::kLink3, {0.081, 0.049, -0.003}, {0.083, 0.038, 0}, 0.066},
    {Link::kLink4, {-0.083, 0.083, 0}, {0, 0, 0.043}, 0.069},
    {Link::kLink5, {0, 0.064, 0.004}, {0, 0.028, -0.168}, 0.067},
    {Link::kLink5, {0, 0, -0.221}, {0, 0.014, -0.197}, 0.067},
    {Link::kLink6, {0.026, 0.007, 0.005}, {0.079, 0.032, 0}, 0.055},
    {Link::kLink6, {0.032, -0.007, 0.004}, {0.088, -0.021, 0}, 0.054},
    {Link::kLink6, {0.042, -0.002, 0.005}, {0.004, 0, 0.006}, 0.056},
    {Link::kLink7, {0.024, 0.022, 0.079}, {0.041, 0.043, 0.083}, 0.04},
    {Link::kLink7, {0.012, 0.022, 0.078}, {-0.014, 0.006, 0.074}, 0.038},
    {Link::kLink7, {0.011, -0.003, 0.076}, {-0.008, -0.012, 0.074}, 0.043},
    {Link::kHand, {0, 0.032, 0.026}, {-0.002, -0.032, 0.022}, 0.045},
    {Link::kHand, {0.005, -0.064, 0.017}, {0.003, -0.065, 0.028}, 0.049},
    {Link::kHand, {0, 0.063, 0.022}, {0, 0.071, 0.033}, 0.041},
};
inline constexpr int kNumLinkCollisionCapsules =
    sizeof(kLinkCollisionCapsules) / sizeof(kLinkCollisionCapsules[0]);

// A published finger collision box in the left finger frame: centre, rpy and
// full edge lengths. The right finger uses the same boxes in its own frame.
struct BoxSpec {
  double center[3];
  double rpy[3];
  double size[3];
};
inline constexpr BoxSpec kFingerBoxes[] = {
    {{0, 0.0185, 0.011}, {0, 0, 0}, {0.022, 0.015, 0.020}},
    {{0, 0.0068, 0.0022}, {0, 0, 0}, {0.022, 0.0088, 0.0038}},
    {{0, 0.0159, 0.02835}, {kPi / 6, 0, 0}, {0.0175, 0.007, 0.0235}},
    {{0, 0.00758, 0.04525}, {0, 0, 0}, {0.0175, 0.0152, 0.0185}},  // grasp pad
};
inline constexpr int kNumFingerBoxes = sizeof(kFingerBoxes) / sizeof(kFingerBoxes[0]);

// True when every q[i] lies in [lower - tol, upper + tol]; false for NaN.
bool WithinLimits(const double* q, double tol = 0.0);
inline bool WithinLimits(const JointVector& q, double tol = 0.0) {
  return WithinLimits(q.data(), tol);
}
// Clamps each joint into its limits.
JointVector ClampToLimits(const JointVector& q);

}  // namespace scn::panda
