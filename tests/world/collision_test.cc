#include "core/world/collision.h"

#include <gtest/gtest.h>

#include "core/geometry/pose.h"
#include "core/world/shapes.h"

namespace scn {
namespace {

Pose At(double x, double y, double z) {
  Pose X = Pose::Identity();
  X.translation() = Vec3(x, y, z);
  return X;
}

class CollisionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    cube_ = CollisionMesh::Create(MakeBoxMesh(Vec3(0.1, 0.1, 0.1)));
    small_ = CollisionMesh::Create(MakeBoxMesh(Vec3(0.02, 0.02, 0.02)));
    scene_.AddObject(cube_, At(0, 0, 0.05));  // resting on the table
    scene_.SetTable(1.0, 1.6);
  }
  std::shared_ptr<const CollisionMesh> cube_, small_;
  CollisionScene scene_;
};

TEST_F(CollisionTest, TouchingFacesCollide) {
  // Small cube resting exactly on the big cube's top face.
  EXPECT_TRUE(scene_.CollidesWithObjects(*small_, At(0, 0, 0.11)));
  // Resting exactly on the table top.
  EXPECT_TRUE(scene_.CollidesWithTable(*small_, At(0.3, 0.3, 0.01)));
}

TEST_F(CollisionTest, OneMillimetreApartIsFree) {
  EXPECT_FALSE(scene_.Collides(*small_, At(0, 0, 0.111)));       // above the cube
  EXPECT_FALSE(scene_.Collides(*small_, At(0.061, 0, 0.05)));    // beside the cube
  EXPECT_FALSE(scene_.Collides(*small_, At(0.3, 0.3, 0.011)));   // above the table
}

TEST_F(CollisionTest, PenetrationCollides) {
  EXPECT_TRUE(scene_.Collides(*small_, At(0.055, 0, 0.05)));
  EXPECT_TRUE(scene_.Collides(*small_, At(0.3, 0.3, 0.005)));
  // Rotated 45 degrees about z, corner poking into the cube's side.
  Pose X = At(0.063, 0, 0.05);
  X.linear() = AxisAngle(Vec3::UnitZ(), M_PI / 4);
  EXPECT_TRUE(scene_.Collides(*small_, X));
}

TEST_F(CollisionTest, NestedMeshesCollide) {
  // No triangles cross, but the small cube is inside the big one.
  EXPECT_TRUE(scene_.CollidesWithObjects(*small_, At(0.01, -0.01, 0.05)));
  // And the other way: a big query swallowing a small scene object.
  CollisionScene s;
  s.AddObject(small_, At(0.2, 0.2, 0.2));
  EXPECT_TRUE(s.CollidesWithObjects(*cube_, At(0.2, 0.2, 0.2)));
  // Fully below the table top: inside the table solid.
  EXPECT_TRUE(scene_.CollidesWithTable(*small_, At(0.3, 0.3, -0.04)));
}

TEST_F(CollisionTest, FarAwayIsFree) {
  EXPECT_FALSE(scene_.Collides(*small_, At(0.3, -0.5, 0.2)));
}

TEST_F(CollisionTest, WindingNumberInsideOutside) {
  EXPECT_NEAR(cube_->WindingNumber(Vec3(0.01, 0.02, -0.03)), 1.0, 1e-9);
  EXPECT_NEAR(cube_->WindingNumber(Vec3(0.2, 0.0, 0.0)), 0.0, 1e-9);
}

// Clearance labels: a pose free by contact collides once the margin asked
// for exceeds its gap, to the table and to objects alike; a skipped object
// asks no margin; zero clearance is the contact test.
TEST_F(CollisionTest, ClearanceCountsPosesNearerThanTheMargin) {
  const Pose above_cube = At(0, 0, 0.115);       // 5 mm over the cube's top face
  const Pose beside_cube = At(0.0, 0.063, 0.1);  // 3 mm off its side face
  const Pose above_table = At(0.3, 0.3, 0.014);  // 4 mm over the table
  for (const Pose& X : {above_cube, beside_cube, above_table}) {
    EXPECT_FALSE(scene_.Collides(*small_, X));
    EXPECT_FALSE(scene_.WithinClearance(*small_, X, 0.0));
    EXPECT_FALSE(scene_.WithinClearance(*small_, X, 0.002));
    EXPECT_TRUE(scene_.WithinClearance(*small_, X, 0.006));
  }
  EXPECT_FALSE(scene_.WithinClearance(*small_, above_cube, 0.0045));
  EXPECT_TRUE(scene_.WithinClearance(*small_, above_cube, 0.0055));
  EXPECT_FALSE(scene_.WithinClearance(*small_, above_cube, 0.006, /*skip_object=*/0));
  EXPECT_TRUE(scene_.WithinClearance(*small_, At(0, 0, 0.11), 0.0));        // touching
  EXPECT_FALSE(scene_.WithinClearance(*small_, At(0.3, 0.3, 0.05), 0.03));  // 4 cm clear
}

// Without the table: a pose that touches or nears only the table is free,
// one that touches or nears an object still collides.
TEST_F(CollisionTest, ClearanceWithoutTheTableAsksAboutObjectsOnly) {
  const Pose into_table = At(0.3, 0.3, 0.005);   // 5 mm into the table top
  const Pose above_table = At(0.3, 0.3, 0.014);  // 4 mm over it
  const Pose above_cube = At(0, 0, 0.115);       // 5 mm over the cube
  ASSERT_TRUE(scene_.Collides(*small_, into_table));
  for (double clearance : {0.0, 0.006}) {
    EXPECT_FALSE(scene_.WithinClearance(*small_, into_table, clearance, -1, false)) << clearance;
    EXPECT_FALSE(scene_.WithinClearance(*small_, above_table, clearance, -1, false)) << clearance;
  }
  EXPECT_TRUE(scene_.WithinClearance(*small_, above_table, 0.006, -1, true));
  EXPECT_TRUE(scene_.WithinClearance(*small_, above_cube, 0.006, -1, false));
  EXPECT_TRUE(scene_.WithinClearance(*small_, At(0, 0, 0.11), 0.0, -1, false));  // touching
}

TEST(TransformBoundsTest, RotatedBoxBoundsContainCorners) {
  Aabb b;
  b.min = Vec3(-0.1, -0.2, -0.3);
  b.max = Vec3(0.1, 0.2, 0.3);
  Pose X = At(1, 2, 3);
  X.linear() = AxisAngle(Vec3(1, 1, 0), 0.7);
  const Aabb w = TransformBounds(X, b);
  for (int i = 0; i < 8; ++i) {
    const Vec3 c((i & 1) ? b.max.x() : b.min.x(), (i & 2) ? b.max.y() : b.min.y(),
                 (i & 4) ? b.max.z() : b.min.z());
    const Vec3 p = X * c;
    EXPECT_TRUE((p.array() >= w.min.array() - 1e-12).all() && (p.array() <= w.max.array() + 1e-12).all());
  }
}

}  // namespace
}  // namespace scn
