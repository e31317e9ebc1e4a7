// The one collision-query interface that the learned model and every
// baseline implement. A checker scores 6-DOF poses of an object in a scene;
// scene and object clouds are encoded once and the encodings reused for any
// number of queries.
//
// Frames and units: everything is in the checker's model frame M (for the
// learned model: table top at z = 0, table centre at the origin), metres.
// Object clouds are given in the object's own frame O; the checker centres
// them on their centroid c internally, but poses always place frame O:
// X_MO maps object-frame points into M.
//
// Layouts (caller-owned, row-major, float32):
//   cloud:  n x 3             [x y z]
//   poses:  n x 12            [R00 R01 R02 R10 R11 R12 R20 R21 R22 tx ty tz]
//                              (R row-major, then the translation)
//   probabilities: n float    collision probability in [0, 1]
//   out_of_volume: n uint8    1 when the pose cannot be scored (the object
//                              centroid lies outside the scene volume);
//                              its probability is written as 0
// Link queries use Q configurations x L links, configuration-major:
//   poses Q x L x 12, probabilities and flags Q x L.
//
// Validation: public entry points reject NaN/inf values, empty or oversize
// clouds and rotations that are not orthonormal (max |R^T R - I| > 1e-3, or
// det <= 0) with InvalidArgument naming the first bad row, and write no
// output in that case.
//
// Thread safety: every const method may be called concurrently; encodings
// are immutable and shareable across threads.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geometry/pose_rows.h"  // pose rows, validation, the volume rule
#include "core/geometry/types.h"

namespace scn {

// What a checker is, for users choosing one and for the service's info RPC.
struct CheckerCapabilities {
  std::string name;           // "learned", "mc-fcl", "ground-truth", ...
  bool exact = false;         // answers are exact for the geometry it sees
  bool probabilistic = true;  // probabilities are graded, not only 0 / 1
  double default_threshold = 0.5;  // collision iff probability > threshold
  Aabb volume_M;              // poses whose centroid leaves it are out of volume
};

// An encoded scene. Immutable; `bytes()` is what a cache should charge.
class SceneEncoding {
 public:
  virtual ~SceneEncoding() = default;
  virtual size_t bytes() const = 0;
  int64_t points_in = 0;       // points given
  int64_t points_kept = 0;     // points used (inside the volume, after sampling)
  int64_t points_outside = 0;  // points dropped outside the volume
  double encode_seconds = 0;
};

// An encoded object. Immutable; `centroid_O` is the centroid of its cloud.
class ObjectEncoding {
 public:
  virtual ~ObjectEncoding() = default;
  virtual size_t bytes() const = 0;
  Vec3 centroid_O = Vec3::Zero();
  int64_t points_in = 0;
  double encode_seconds = 0;
};

// Limits enforced by the public entry points.
struct CheckerLimits {
  int64_t max_cloud_points = 4'000'000;
  int64_t max_poses_per_call = 16'000'000;
};

class CollisionChecker {
 public:
  virtual ~CollisionChecker() = default;

  virtual CheckerCapabilities capabilities() const = 0;
  const CheckerLimits& limits() const { return limits_; }
  void set_limits(const CheckerLimits& limits) { limits_ = limits; }

  // cloud_M: n x 3 scene points in M.
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> EncodeScene(const float* cloud_M,
                                                                    int64_t n) const;
  // cloud_O: n x 3 object points in the object's frame O.
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> EncodeObject(const float* cloud_O,
                                                                      int64_t n) const;

  // Scores n poses X_MO of `object` in `scene`.
  absl::Status ScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                          const float* poses, int64_t n, float* probabilities,
                          uint8_t* out_of_volume) const;

  // ScorePoses for poses the caller has already validated with ValidatePoses
  // (core/geometry/pose_rows.h): the service validates each request's poses
  // once where they enter it (server/proto_codec), so a bad request fails
  // alone before it is batched, and then scores many requests in one call
  // without a second pass over them. The count (against
  // limits().max_poses_per_call) and the output buffers are still checked.
  absl::Status ScoreValidatedPoses(const SceneEncoding& scene, const ObjectEncoding& object,
                                   const float* poses, int64_t n, float* probabilities,
                                   uint8_t* out_of_volume) const;

  // Scores Q configurations of L rigid links (robot links and attached
  // objects, each encoded as an object): poses Q x L x 12, outputs Q x L.
  absl::Status ScoreLinks(const SceneEncoding& scene, const ObjectEncoding* const* links,
                          int num_links, const float* poses, int64_t num_configs,
                          float* probabilities, uint8_t* out_of_volume) const;
  // ScoreLinks for link poses that are valid by construction: a robot
  // adapter that composed them from forward kinematics and frames it
  // validated once (RobotCollisionChecker's trajectory query) skips the
  // per-row rotation check, a sixth of a robot query's time in process.
  // Counts, links and output buffers are still checked.
  absl::Status ScoreValidatedLinks(const SceneEncoding& scene, const ObjectEncoding* const* links,
                                   int num_links, const float* poses, int64_t num_configs,
                                   float* probabilities, uint8_t* out_of_volume) const;

 protected:
  // Hooks: inputs are validated before these run.
  virtual absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud_M,
                                                                              int64_t n) const = 0;
  virtual absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(
      const float* cloud_O, int64_t n) const = 0;
  virtual absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                                    const float* poses, int64_t n, float* probabilities,
                                    uint8_t* out_of_volume) const = 0;
  // Default: one DoScorePoses call per link over a gathered pose buffer.
  // Learned checkers override it to batch all links at once.
  virtual absl::Status DoScoreLinks(const SceneEncoding& scene, const ObjectEncoding* const* links,
                                    int num_links, const float* poses, int64_t num_configs,
                                    float* probabilities, uint8_t* out_of_volume) const;

 private:
  CheckerLimits limits_;
};

}  // namespace scn
