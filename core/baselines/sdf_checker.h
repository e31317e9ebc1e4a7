// Field-lookup baselines: points of one side looked up in the other side's
// point field. The "SDF" here is the narrow-band point field of
// point_field.h (f = min(d, band) - r, with fill below seen surfaces): the
// same field whose zero level set McFclChecker meshes with its default
// (point-field) reconstruction, sampled trilinearly.
//
// "mc-sdf-scene" (McSdfSceneChecker): the object cloud (subsampled to at
// most max_object_points, evenly by index) is moved by each pose into M and
// looked up in the scene field. m = the smallest value over the points.
//
// "mc-sdf-object" (McSdfObjectChecker): the scene points near the object
// (within its bounding sphere around the pose; found through a bucket grid)
// are moved into O and looked up in the object field, m_O = the smallest
// value. Scene points alone cannot see an object buried inside a scene
// solid, so as in CollisionScene's containment rule one object point (the
// one nearest its centroid) is also looked up in the scene field, m_S; the
// score uses min(m_O / pitch_O, m_S / pitch_S) in place of m / pitch.
//
// Probability: sigmoid(-m / pitch) of the field's pitch, graded so that
// average precision means something; it is > 0.5 exactly when m < 0 (a
// point inside the other side's solid), so the default threshold 0.5 is the
// plain "any point inside" test. Out of volume: common.h (the learned
// checker's rule), probability 0. Scene points outside `volume_M` are
// dropped. Poses are split over `threads` threads per call
// (core/common/parallel_for.h). Frames,
// layouts, validation and thread safety as CollisionChecker.
#pragma once

#include <memory>

#include "absl/status/statusor.h"
#include "core/baselines/common.h"
#include "core/baselines/point_field.h"
#include "core/engine/collision_checker.h"

namespace scn::baselines {

struct McSdfOptions {
  PointFieldOptions scene_field = PointFieldOptions::SceneDefaults();
  PointFieldOptions object_field = PointFieldOptions::ObjectDefaults();
  int64_t max_object_points = 1024;  // mc-sdf-scene's query points; >= 1
  Aabb volume_M = ModelVolume();
  int threads = 0;  // per ScorePoses call; 0 = hardware threads
};

// "mc-sdf-scene": object points in the scene field.
class McSdfSceneChecker final : public CollisionChecker {
 public:
  // InvalidArgument for bad field options, volume, max_object_points < 1 or
  // threads < 0.
  static absl::StatusOr<std::unique_ptr<McSdfSceneChecker>> Create(
      const McSdfOptions& options = {});

  CheckerCapabilities capabilities() const override;  // exact = false, probabilistic
  const McSdfOptions& options() const { return options_; }

 protected:
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud_M,
                                                                     int64_t n) const override;
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud_O,
                                                                       int64_t n) const override;
  absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                            const float* poses, int64_t n, float* probabilities,
                            uint8_t* out_of_volume) const override;

 private:
  explicit McSdfSceneChecker(const McSdfOptions& options) : options_(options) {}
  McSdfOptions options_;
};

// "mc-sdf-object": scene points in the object field (plus containment).
class McSdfObjectChecker final : public CollisionChecker {
 public:
  // InvalidArgument as McSdfSceneChecker::Create.
  static absl::StatusOr<std::unique_ptr<McSdfObjectChecker>> Create(
      const McSdfOptions& options = {});

  CheckerCapabilities capabilities() const override;  // exact = false, probabilistic
  const McSdfOptions& options() const { return options_; }

 protected:
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud_M,
                                                                     int64_t n) const override;
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud_O,
                                                                       int64_t n) const override;
  absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                            const float* poses, int64_t n, float* probabilities,
                            uint8_t* out_of_volume) const override;

 private:
  explicit McSdfObjectChecker(const McSdfOptions& options) : options_(options) {}
  McSdfOptions options_;
};

}  // namespace scn::baselines
