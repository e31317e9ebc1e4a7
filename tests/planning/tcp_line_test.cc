#include "core/planning/tcp_line.h"

#include <gtest/gtest.h>

#include "core/common/random.h"
#include "core/robot/kinematics.h"

namespace scn::planning {
namespace {

using panda::JointVector;

// Every waypoint's TCP on the segment from X0 along delta, orientation kept.
void ExpectOnTheLine(const Pose& X0, const Vec3& delta, const std::vector<JointVector>& line) {
  const Vec3 dir = delta.normalized();
  double last = 0;
  for (size_t k = 0; k < line.size(); ++k) {
    const Pose X = panda::TcpPose(line[k]);
    const Vec3 d = X.translation() - X0.translation();
    EXPECT_LT((d - d.dot(dir) * dir).norm(), 1e-4) << "waypoint " << k << " off the line";
    EXPECT_GT(d.dot(dir), last) << "waypoint " << k << " not further along";
    last = d.dot(dir);
    EXPECT_LT(Eigen::AngleAxisd(X.linear() * X0.linear().transpose()).angle(), 1e-4);
    EXPECT_TRUE(panda::WithinLimits(line[k]));
  }
}

TEST(TcpLineTest, WaypointsFollowTheLineNotAChord) {
  const JointVector q = Eigen::Map<const JointVector>(panda::kInitialConfiguration);
  const Vec3 down(0.05, 0.0, -0.15);
  auto line = StraightTcpLine(q, down, 10);
  ASSERT_TRUE(line.ok()) << line.status();
  ASSERT_EQ(line->size(), 10u);
  const Pose X0 = panda::TcpPose(q);
  ExpectOnTheLine(X0, down, *line);
  EXPECT_LT((panda::TcpPose(line->back()).translation() - X0.translation() - down).norm(), 1e-4);
  // The joint-space chord between the same ends bows off the line: what
  // the line is for.
  const JointVector mid = 0.5 * (q + line->back());
  const Vec3 d = panda::TcpPose(mid).translation() - X0.translation();
  EXPECT_GT((d - d.dot(down.normalized()) * down.normalized()).norm(), 1e-3);
  EXPECT_FALSE(StraightTcpLine(q, down, 0).ok());
}

TEST(TcpLineTest, ALineWithoutIkPartWayIsCutShort) {
  // Configurations drawn inside the limits until a 0.3 m lift runs out of
  // nearby IK part way (a joint reaching its limit): the move then goes as
  // far as the line has IK.
  Rng rng(7);
  const Vec3 up(0, 0, 0.3);
  int found = 0;
  for (int t = 0; t < 400 && found == 0; ++t) {
    JointVector q;
    for (int j = 0; j < panda::kNumJoints; ++j)
      q[j] = rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
    std::vector<JointVector> solved;
    auto line = StraightTcpLine(q, up, 10, &solved);
    if (line.ok() || solved.empty()) continue;
    ++found;
    EXPECT_EQ(line.status().code(), absl::StatusCode::kNotFound);
    std::string why;
    auto move = TcpLineOrChord(q, up, 10, &why);
    ASSERT_TRUE(move.ok()) << move.status();
    EXPECT_EQ(move->size(), solved.size());
    EXPECT_LT(move->size(), 10u);
    EXPECT_NE(why.find("cut short"), std::string::npos) << why;
    ExpectOnTheLine(panda::TcpPose(q), up, *move);
  }
  EXPECT_EQ(found, 1) << "no configuration in 400 whose lift is cut short";
}

}  // namespace
}  // namespace scn::planning
