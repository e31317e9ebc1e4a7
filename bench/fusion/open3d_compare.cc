// Open3D's ScalableTSDFVolume on the frames scn_bench_fusion --dump wrote:
// the same two views (the robot's pixels zeroed), the same voxel size and
// truncation; it writes each object's cloud (open3d.xyz) and times
// (open3d_ms.txt) beside the frames, and scn_bench_fusion --score-open3d
// scores them as it scores its own. Built and run only by
// scripts/open3d_tsdf_compare.sh (Open3D is not a dependency of the
// project): it measures whether adopting Open3D would pay.
// Usage: open3d_compare DUMP_DIR
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Vec3 = Eigen::Vector3d;

double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: open3d_compare DUMP_DIR\n");
    return 2;
  }
  std::vector<std::filesystem::path> objects;
  for (const auto& e : std::filesystem::directory_iterator(argv[1]))
    if (e.is_directory()) objects.push_back(e.path());
  std::sort(objects.begin(), objects.end());
  for (const auto& dir : objects) {
    Vec3 lo, hi;
    double table_z, voxel, trunc;
    std::ifstream(dir / "volume.txt") >> lo.x() >> lo.y() >> lo.z() >> hi.x() >> hi.y() >> hi.z() >>
        table_z >> voxel >> trunc;
    open3d::pipelines::integration::ScalableTSDFVolume volume(
        voxel, trunc, open3d::pipelines::integration::TSDFVolumeColorType::NoColor);
    std::string name;
    std::ifstream(dir / "name.txt") >> name;
    std::ifstream views(dir / "views.txt");
    std::string line;
    double integrate_ms = 0;
    int n_views = 0;
    for (int v = 0; std::getline(views, line); ++v) {
      std::istringstream in(line);
      int w, h;
      double fx, fy, cx, cy;
      in >> w >> h >> fx >> fy >> cx >> cy;
      Eigen::Matrix4d X_BC;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) in >> X_BC(r, c);
      open3d::geometry::Image depth, color;
      depth.Prepare(w, h, 1, 4);
      color.Prepare(w, h, 3, 1);
      std::ifstream(dir / ("view_" + std::to_string(v) + ".f32"), std::ios::binary)
          .read(reinterpret_cast<char*>(depth.data_.data()), std::streamsize(4 * w * h));
      const auto t0 = std::chrono::steady_clock::now();
      // Bounded as the project's volume is: pixels whose point lies outside
      // the box (grown by the truncation) are dropped, or the scalable
      // volume would integrate the whole frustum (the table, the floor).
      float* z = reinterpret_cast<float*>(depth.data_.data());
      for (int px = 0; px < w * h; ++px) {
        if (z[px] <= 0) continue;
        const Vec3 p_C((px % w - cx) * z[px] / fx, (px / w - cy) * z[px] / fy, z[px]);
        const Vec3 p_B = X_BC.topLeftCorner<3, 3>() * p_C + X_BC.topRightCorner<3, 1>();
        if ((p_B.array() < lo.array() - trunc).any() || (p_B.array() > hi.array() + trunc).any())
          z[px] = 0;
      }
      auto rgbd =
          open3d::geometry::RGBDImage::CreateFromColorAndDepth(color, depth, 1.0, 3.0, false);
      volume.Integrate(*rgbd, open3d::camera::PinholeCameraIntrinsic(w, h, fx, fy, cx, cy),
                       X_BC.inverse());
      integrate_ms += Ms(t0);
      ++n_views;
    }
    const auto t1 = std::chrono::steady_clock::now();
    std::shared_ptr<open3d::geometry::PointCloud> cloud = volume.ExtractPointCloud();
    const double extract_ms = Ms(t1);
    // The cloud and the times, for scn_bench_fusion --score-open3d to score
    // exactly as it scores its own.
    std::ofstream xyz(dir / "open3d.xyz");
    for (const Vec3& p : cloud->points_) xyz << p.x() << " " << p.y() << " " << p.z() << "\n";
    std::ofstream(dir / "open3d_ms.txt")
        << integrate_ms / std::max(1, n_views) << " " << extract_ms << "\n";
    std::printf("%s: %zu points, integrate %.1f ms a view, extract %.1f ms\n", name.c_str(),
                cloud->points_.size(), integrate_ms / std::max(1, n_views), extract_ms);
  }
  return 0;
}
