// "point-distance": a non-learned baseline checker on the point clouds
// themselves. A pose is in collision when some point of the transformed
// object cloud lies closer than `clearance` to some scene point; the answer
// is exact for the clouds as given (probability 1 or 0, nothing learned, no
// surfaces reconstructed), so it is only as good as the clouds are dense and
// complete. Useful to run and test the service without a model file, and as
// a reference the learned model can be compared against.
//
// Frames and layouts as CollisionChecker. Scene points outside the scene
// volume are dropped (like the learned model); a pose whose object centroid
// leaves the volume is out of volume (CentroidInVolume, the rule every
// checker shares). Object points far outside the grid (any distance, up to
// float's range) are simply far from every scene point.
//
// Cost: the scene is binned into a dense grid of cubic cells of side
// (about) `clearance` over the volume, plus blocks of 4^3 cells that know
// their distance to the nearest occupied block. A pose whose object
// (centroid and radius) cannot reach an occupied block is free at once;
// otherwise each object point costs one lookup in a dilated occupancy map,
// and only points next to occupied cells are checked against the scene
// points of the 27 cells around them. Memory: 5 bytes per cell (3.1 MB for
// the default volume at 1 cm) plus 12 bytes per kept point.
#pragma once

#include <cstdint>
#include <memory>

#include "core/engine/collision_checker.h"
#include "core/geometry/pose_rows.h"

namespace scn::baselines {

struct PointDistanceOptions {
  double clearance = 0.01;  // m, in [0.002, 0.1]
  // The default is the learned model's table volume (core/geometry/pose_rows.h).
  Aabb volume_M = ModelVolume();
  // Object clouds are subsampled to at most this many points (evenly by
  // index; 0 keeps all).
  int64_t max_object_points = 1024;
};

class PointDistanceChecker final : public CollisionChecker {
 public:
  // InvalidArgument for a clearance out of range, an empty volume or one
  // needing more than 64M cells.
  static absl::StatusOr<std::unique_ptr<PointDistanceChecker>> Create(
      const PointDistanceOptions& options);

  CheckerCapabilities capabilities() const override;
  const PointDistanceOptions& options() const { return options_; }

 protected:
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud_M,
                                                                     int64_t n) const override;
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud_O,
                                                                       int64_t n) const override;
  absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                            const float* poses, int64_t n, float* probabilities,
                            uint8_t* out_of_volume) const override;

 private:
  explicit PointDistanceChecker(const PointDistanceOptions& options);
  PointDistanceOptions options_;
  double cell_ = 0;  // grid cell side, m
  int dims_[3] = {0, 0, 0};
  Vec3 origin_M_ = Vec3::Zero();  // lower corner of cell (0, 0, 0)
};

}  // namespace scn::baselines
