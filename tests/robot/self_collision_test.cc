#include "core/robot/self_collision.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/common/random.h"

namespace scn::panda {
namespace {

JointVector Q(std::initializer_list<double> v) {
  JointVector q;
  int i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

TEST(SelfCollisionTest, CapsuleDistanceKnownCases) {
  const Capsule a{Vec3(0, 0, 0), Vec3(1, 0, 0), 0.1};
  // Parallel, 0.5 apart.
  EXPECT_NEAR(SelfCollisionChecker::Distance(a, {Vec3(0, 0.5, 0), Vec3(1, 0.5, 0), 0.1}), 0.3,
              1e-12);
  // Crossing above the middle.
  EXPECT_NEAR(SelfCollisionChecker::Distance(a, {Vec3(0.5, -1, 0.3), Vec3(0.5, 1, 0.3), 0.05}),
              0.15, 1e-12);
  // End to end along the same line.
  EXPECT_NEAR(SelfCollisionChecker::Distance(a, {Vec3(2, 0, 0), Vec3(3, 0, 0), 0.1}), 0.8, 1e-12);
  // Endpoint against an interior point, skewed.
  EXPECT_NEAR(SelfCollisionChecker::Distance(a, {Vec3(1.3, 0.4, 0), Vec3(1.3, 0.4, 2), 0.0}), 0.4,
              1e-12);
  // Degenerate segments (spheres).
  EXPECT_NEAR(SelfCollisionChecker::Distance({Vec3(0, 0, 0), Vec3(0, 0, 0), 0.1},
                                             {Vec3(0, 0, 1), Vec3(0, 0, 1), 0.2}),
              0.7, 1e-12);
  // Overlap is negative.
  EXPECT_NEAR(SelfCollisionChecker::Distance(a, {Vec3(0.5, 0.15, -1), Vec3(0.5, 0.15, 1), 0.1}),
              -0.05, 1e-12);
}

TEST(SelfCollisionTest, CapsuleDistanceMatchesBruteForce) {
  Rng rng(4);
  for (int k = 0; k < 200; ++k) {
    Capsule a, b;
    for (Capsule* c : {&a, &b}) {
      c->p0_L = Vec3(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
      c->p1_L = Vec3(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
      c->radius = 0;
    }
    if (k % 5 == 0) b.p1_L = b.p0_L + 2.0 * (a.p1_L - a.p0_L);  // parallel
    double brute = 1e9;
    for (int i = 0; i <= 400; ++i) {
      const Vec3 p = a.p0_L + (i / 400.0) * (a.p1_L - a.p0_L);
      for (int j = 0; j <= 400; ++j) {
        brute = std::min(brute, (p - (b.p0_L + (j / 400.0) * (b.p1_L - b.p0_L))).norm());
      }
    }
    const double d = SelfCollisionChecker::Distance(a, b);
    EXPECT_LE(d, brute + 1e-12);
    EXPECT_GT(d, brute - 0.01);
  }
}

TEST(SelfCollisionTest, DefaultPairs) {
  SelfCollisionChecker checker;
  EXPECT_EQ(checker.pairs().size(), 26u);
  EXPECT_EQ(checker.capsules().size(), static_cast<size_t>(kNumSelfCollisionCapsules));
  for (const LinkPair& p : checker.pairs()) EXPECT_GE(int(p.b) - int(p.a), 2);
}

TEST(SelfCollisionTest, KnownFreeConfigurations) {
  SelfCollisionChecker checker;
  // The zero configuration is collision-free but joint 4 is out of limits.
  const auto zero = checker.Check(JointVector::Zero());
  EXPECT_FALSE(zero.in_collision);
  EXPECT_FALSE(zero.within_limits);
  EXPECT_FALSE(zero.valid());
  EXPECT_GT(zero.min_distance, 0.0);
  const auto init = checker.Check(Eigen::Map<const JointVector>(kInitialConfiguration));
  EXPECT_TRUE(init.valid());
  EXPECT_GT(init.min_distance, 0.02);
  EXPECT_EQ(init.colliding_pairs, 0u);
  // A ready pose: elbow bent, hand down.
  EXPECT_TRUE(checker.Check(Q({0, -0.785, 0, -2.356, 0, 1.571, 0.785})).valid());
}

TEST(SelfCollisionTest, FoldedConfigurationsCollide) {
  SelfCollisionChecker checker;
  struct Case {
    JointVector q;
    Link a, b;  // a pair expected among the colliding ones
  };
  const std::vector<Case> cases = {
      // Shoulder forward, elbow fully bent, wrist up: hand folds into the base.
      {Q({0, 1.7628, 0, -3.0718, 0, 3.7, 0}), Link::kLink0, Link::kLink7},
      // Elbow fully bent, wrist folded back: the hand hits the shoulder.
      {Q({0, 0, 0, -3.0718, 0, 2.0, 0}), Link::kLink1, Link::kHand},
      // Shoulder fully forward, elbow fully bent: hand against the upper arm.
      {Q({0, 1.7628, 0, -3.0718, 0, 0.5, 0}), Link::kLink2, Link::kHand},
  };
  for (const Case& c : cases) {
    const auto r = checker.Check(c.q);
    EXPECT_TRUE(r.within_limits);
    EXPECT_TRUE(r.in_collision);
    EXPECT_LT(r.min_distance, 0.0);
    bool found = false;
    for (size_t k = 0; k < checker.pairs().size(); ++k) {
      if ((r.colliding_pairs >> k) & 1) {
        found |= checker.pairs()[k].a == c.a && checker.pairs()[k].b == c.b;
      }
    }
    EXPECT_TRUE(found) << LinkName(c.a) << "-" << LinkName(c.b);
  }
}

TEST(SelfCollisionTest, MarginAndBitmask) {
  SelfCollisionChecker checker;
  const JointVector init = Eigen::Map<const JointVector>(kInitialConfiguration);
  const auto r0 = checker.Check(init);
  const auto r1 = checker.Check(init, r0.min_distance + 1e-6);
  EXPECT_TRUE(r1.in_collision);
  ASSERT_GE(r1.closest_pair, 0);
  EXPECT_EQ(r1.colliding_pairs, uint64_t{1} << r1.closest_pair);
}

TEST(SelfCollisionTest, BatchMatchesSingleAndFlagsLimits) {
  SelfCollisionChecker checker;
  Rng rng(8);
  const int n = 3000;
  std::vector<double> q(n * kNumJoints);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < kNumJoints; ++j)
      q[i * 7 + j] = rng.Uniform(kLowerLimits[j] - 0.2, kUpperLimits[j] + 0.2);
  }
  std::vector<SelfCollisionResult> out(n);
  checker.CheckBatch(q.data(), n, 0.0, out.data());
  int out_of_limits = 0, colliding = 0;
  for (int i = 0; i < n; ++i) {
    const JointVector qi = Eigen::Map<const JointVector>(&q[i * 7]);
    const auto single = checker.Check(qi);
    EXPECT_EQ(out[i].within_limits, WithinLimits(qi));
    EXPECT_EQ(out[i].in_collision, single.in_collision);
    EXPECT_EQ(out[i].min_distance, single.min_distance);
    EXPECT_EQ(out[i].colliding_pairs, single.colliding_pairs);
    out_of_limits += !out[i].within_limits;
    colliding += out[i].in_collision;
  }
  EXPECT_GT(out_of_limits, 0);
  EXPECT_GT(colliding, 0);
  EXPECT_LT(colliding, n / 4);
}

// The pruned search equals checking every pair on its own.
TEST(SelfCollisionTest, PruningIsExact) {
  SelfCollisionChecker checker;
  std::vector<SelfCollisionChecker> singles;
  for (const LinkPair& p : checker.pairs()) singles.push_back(*SelfCollisionChecker::Create({p}));
  Rng rng(21);
  for (int k = 0; k < 2000; ++k) {
    JointVector q;
    for (int i = 0; i < kNumJoints; ++i) q[i] = rng.Uniform(kLowerLimits[i], kUpperLimits[i]);
    const double margin = (k % 2) ? 0.0 : 0.05;
    const auto full = checker.Check(q, margin);
    double best = INFINITY;
    uint64_t mask = 0;
    for (size_t p = 0; p < singles.size(); ++p) {
      const auto r = singles[p].Check(q, margin);
      best = std::min(best, r.min_distance);
      if (r.in_collision) mask |= uint64_t{1} << p;
    }
    EXPECT_EQ(full.min_distance, best);
    EXPECT_EQ(full.colliding_pairs, mask);
  }
}

TEST(SelfCollisionTest, CreateValidatesPairs) {
  EXPECT_EQ(SelfCollisionChecker::Create({{Link::kLink2, Link::kLink2}}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SelfCollisionChecker::Create({{Link::kLink2, Link::kLeftFinger}}).status().code(),
            absl::StatusCode::kInvalidArgument);
  std::vector<LinkPair> many(65, {Link::kLink0, Link::kLink5});
  EXPECT_EQ(SelfCollisionChecker::Create(many).status().code(), absl::StatusCode::kInvalidArgument);
  const auto custom = SelfCollisionChecker::Create({{Link::kLink5, Link::kHand}});
  ASSERT_TRUE(custom.ok());
  // The excluded pair overlaps at the zero configuration.
  EXPECT_TRUE(custom->Check(JointVector::Zero()).in_collision);
}

}  // namespace
}  // namespace scn::panda
