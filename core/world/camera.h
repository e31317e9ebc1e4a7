// Pinhole camera, the spec's camera-pose distribution, depth images and
// deprojection. Camera frame C is OpenCV's: x right, y down, z forward;
// depth is the z coordinate in C, metres; 0 means no surface.
#pragma once

#include <cstdint>
#include <vector>

#include "core/common/png_writer.h"
#include "core/common/random.h"
#include "core/geometry/types.h"

namespace scn {

struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 616.37;
  double fy = 616.20;
  double cx = 310.26;
  double cy = 236.60;
};

struct Camera {
  CameraIntrinsics intrinsics;
  Pose X_WC = Pose::Identity();  // camera pose in the world (model) frame
};

// The spec's distribution: looking at `target_W`, azimuth U[-0.2, 0.2] rad
// (about the world z axis, measured from the -x side of the table so the
// camera faces +x), elevation U[0.6, 1.0] rad above the table plane,
// distance U[1.5, 2.0] m.
struct CameraPoseRange {
  double azimuth_min = -0.2, azimuth_max = 0.2;
  double elevation_min = 0.6, elevation_max = 1.0;
  double distance_min = 1.5, distance_max = 2.0;
};
Camera SampleCamera(Rng& rng, const Vec3& target_W = Vec3::Zero(),
                    const CameraPoseRange& range = CameraPoseRange());
Camera MakeCamera(double azimuth, double elevation, double distance,
                  const Vec3& target_W = Vec3::Zero());

struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;      // row-major, metres along camera z; 0 = no hit
  std::vector<int32_t> segment;  // id of the mesh each pixel hit, -1 = none
  float at(int u, int v) const { return depth[size_t(v) * width + u]; }
};

// Optional sensor noise, after structured-light / stereo depth cameras:
// per-pixel Gaussian noise growing with depth squared (sigma = sigma_base +
// sigma_quadratic * z^2), random dropout, and dropout at depth edges (a
// pixel whose 4-neighbour is empty or differs by more than edge_jump * z in
// the clean image (the image border is no edge) is dropped with probability edge_dropout; such sensors
// lose most pixels along silhouettes). Valid pixels in row-major order each
// draw one uniform (dropped with probability `dropout`), then, if an edge
// pixel and edge_dropout > 0, one uniform for the edge dropout, then, if
// kept, one normal; a dropped pixel (or one pushed to depth <= 0) becomes
// depth 0, segment -1. Same rng state, same image.
struct DepthNoiseOptions {
  double sigma_base = 0.001;
  double sigma_quadratic = 0.0015;
  double dropout = 0.01;
  double edge_dropout = 0.5;
  double edge_jump = 0.02;  // relative depth step that makes an edge
};
void AddDepthNoise(DepthImage* image, const DepthNoiseOptions& options, Rng& rng);

// Every valid pixel as a point in the world frame (pixel centres at
// integer u, v), rows in row-major pixel order. With `segment_id` >= 0 only
// pixels of that mesh are kept.
PointCloud Deproject(const DepthImage& image, const Camera& camera, int segment_id = -1);
// Projects world points into the image (u, v, depth); depth <= 0 if behind
// (then u, v are NaN). Row i of the result is row i of cloud_W.
Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Project(const PointCloud& cloud_W,
                                                                  const Camera& camera);

// Depth as a colour picture (near yellow, far blue, no hit black).
RgbImage DepthToImage(const DepthImage& image);

// Uniformly samples n rows (with replacement when the cloud has fewer).
PointCloud SamplePoints(const PointCloud& cloud, int n, Rng& rng);

// The rows of a scene cloud in M at or above min_height over the table top
// (z = 0), in order: the scene without its table points, as the planner's
// gripper check sees it.
PointCloud PointsAboveTable(const PointCloud& cloud_M, double min_height);

}  // namespace scn
