// Test-only checkers for the service tests (mocks, not baselines).
//
// "sphere": probability 1 when the pose's translation (the origin of the
// object frame O placed in M) lies within `radius` of some scene point,
// else 0; out of volume when the object's centroid leaves the volume. Brute
// force, tiny clouds only. Parameters (catalogue key=value):
//   radius (m, default 0.05), delay_ms (sleep per ScorePoses call),
//   throw ("1": ScorePoses throws, to test the edge), throw_beyond_x (m:
//   ScorePoses throws when any pose's translation has x beyond it, to fail
//   one request of a merged call).
// Every instance counts its ScorePoses calls and rows, so tests can see
// batching and skipped work.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/engine/collision_checker.h"
#include "core/checkers/catalogue.h"

namespace scn::service::testing {

struct SphereStats {
  std::atomic<int64_t> calls{0};
  std::atomic<int64_t> rows{0};
};

class SphereChecker final : public CollisionChecker {
 public:
  SphereChecker(double radius, int delay_ms, bool throws, std::shared_ptr<SphereStats> stats,
                double throw_beyond_x = 1e30)
      : radius_(radius),
        delay_ms_(delay_ms),
        throws_(throws),
        throw_beyond_x_(throw_beyond_x),
        stats_(std::move(stats)) {}

  CheckerCapabilities capabilities() const override {
    CheckerCapabilities c;
    c.name = "sphere";
    c.exact = true;
    c.probabilistic = false;
    c.default_threshold = 0.5;
    c.volume_M = Aabb{Vec3(-0.5, -0.8, -0.06), Vec3(0.5, 0.8, 0.30)};
    return c;
  }

 protected:
  struct Scene final : SceneEncoding {
    std::vector<Vec3> points;
    size_t bytes() const override { return 1000 + points.size() * sizeof(Vec3); }
  };
  struct Object final : ObjectEncoding {
    size_t bytes() const override { return 100; }
  };

  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud,
                                                                     int64_t n) const override {
    auto s = std::make_shared<Scene>();
    const Aabb vol = capabilities().volume_M;
    for (int64_t i = 0; i < n; ++i) {
      const Vec3 p(cloud[3 * i], cloud[3 * i + 1], cloud[3 * i + 2]);
      if (vol.Contains(p)) s->points.push_back(p);
    }
    s->points_in = n;
    s->points_kept = static_cast<int64_t>(s->points.size());
    s->points_outside = n - s->points_kept;
    return std::shared_ptr<const SceneEncoding>(s);
  }
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud,
                                                                       int64_t n) const override {
    auto o = std::make_shared<Object>();
    Vec3 sum = Vec3::Zero();
    for (int64_t i = 0; i < n; ++i) sum += Vec3(cloud[3 * i], cloud[3 * i + 1], cloud[3 * i + 2]);
    o->centroid_O = sum / static_cast<double>(n);
    o->points_in = n;
    return std::shared_ptr<const ObjectEncoding>(o);
  }
  absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                            const float* poses, int64_t n, float* p, uint8_t* oov) const override {
    stats_->calls.fetch_add(1);
    stats_->rows.fetch_add(n);
    if (throws_) throw std::runtime_error("sphere checker told to throw");
    for (int64_t q = 0; q < n; ++q)
      if (poses[12 * q + 9] > throw_beyond_x_)
        throw std::runtime_error("sphere checker: a pose beyond throw_beyond_x");
    if (delay_ms_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms_));
    const auto& s = static_cast<const Scene&>(scene);
    const Aabb vol = capabilities().volume_M;
    for (int64_t q = 0; q < n; ++q) {
      const Pose X = PoseFromRow12(poses + 12 * q);
      if (!vol.Contains(X * object.centroid_O)) {
        p[q] = 0;
        oov[q] = 1;
        continue;
      }
      oov[q] = 0;
      p[q] = 0;
      for (const Vec3& sp : s.points)
        if ((sp - X.translation()).norm() < radius_) {
          p[q] = 1;
          break;
        }
    }
    return absl::OkStatus();
  }

 private:
  double radius_;
  int delay_ms_;
  bool throws_;
  double throw_beyond_x_;
  std::shared_ptr<SphereStats> stats_;
};

// Registers "sphere" (stats shared through `stats`) into `catalogue`.
// `always_throw`: this entry's ScorePoses always throws.
inline void RegisterSphere(checkers::CheckerCatalogue* catalogue,
                           std::shared_ptr<SphereStats> stats, const std::string& name = "sphere",
                           bool always_throw = false) {
  checkers::CheckerInfo info;
  info.name = name;
  info.description = "test-only sphere checker";
  info.exact = true;
  info.params = {{"radius", "0.05", "m"},
                 {"delay_ms", "0", "sleep per ScorePoses call"},
                 {"throw", "false", "ScorePoses throws"},
                 {"throw_beyond_x", "1e30", "ScoreLinks/ScorePoses throw for a pose beyond this x (m)"}};
  catalogue->Register(info, [stats, always_throw](const checkers::CheckerParams& p,
                                                  const checkers::CheckerEnvironment&)
                                -> absl::StatusOr<checkers::CreatedChecker> {
    auto radius = p.Double("radius", 0, 1);
    auto delay_ms = p.Int("delay_ms", 0, 60000);
    auto throws = p.Bool("throw");
    auto throw_beyond_x = p.Double("throw_beyond_x", -1e30, 1e30);
    if (!radius.ok()) return radius.status();
    if (!delay_ms.ok()) return delay_ms.status();
    if (!throws.ok()) return throws.status();
    if (!throw_beyond_x.ok()) return throw_beyond_x.status();
    checkers::CreatedChecker c;
    c.checker = std::make_unique<SphereChecker>(*radius, static_cast<int>(*delay_ms),
                                                always_throw || *throws, stats,
                                                *throw_beyond_x);
    c.metadata["kind"] = "test";
    return c;
  });
}

}  // namespace scn::service::testing
