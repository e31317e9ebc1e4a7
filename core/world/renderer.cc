#include "core/world/renderer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <limits>
#include <mutex>
#include <vector>

#if defined(__SSE__) || defined(__x86_64__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#define SCN_HAVE_MXCSR 1
#endif

#include "core/common/parallel_for.h"
#include "core/common/status.h"

namespace scn {
namespace {

const char* ErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "none";
    case RTC_ERROR_UNKNOWN:
      return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported cpu";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "?";
}

void EmbreeError(void* /*user*/, RTCError code, const char* message) {
  std::fprintf(stderr, "embree error (%s): %s\n", ErrorName(code), message ? message : "");
}

// Embree's traversal is slow on denormals; set FTZ/DAZ for the scope of a
// render and restore the caller's floating-point mode afterwards.
class ScopedFlushDenormals {
 public:
  ScopedFlushDenormals() {
#ifdef SCN_HAVE_MXCSR
    saved_ = _mm_getcsr();
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
#endif
  }
  ~ScopedFlushDenormals() {
#ifdef SCN_HAVE_MXCSR
    _mm_setcsr(saved_);
#endif
  }
  ScopedFlushDenormals(const ScopedFlushDenormals&) = delete;
  ScopedFlushDenormals& operator=(const ScopedFlushDenormals&) = delete;

 private:
  unsigned int saved_ = 0;
};

constexpr int kTile = 4;  // 4 x 4 pixels per 16-ray packet

}  // namespace

struct DepthRenderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::mutex mutex;                    // guards adding meshes and the commit
  std::atomic<bool> committed{false};  // set once, after rtcCommitScene
  int num_meshes = 0;

  void CommitOnce() {
    if (committed.load(std::memory_order_acquire)) return;
    std::lock_guard<std::mutex> lock(mutex);
    if (committed.load(std::memory_order_relaxed)) return;
    rtcCommitScene(scene);
    committed.store(true, std::memory_order_release);
  }

  // Casts the rays of tile rows [row_begin, row_end) (rows of 4 pixels).
  void RenderTileRows(const Camera& camera, int tile_row_begin, int tile_row_end,
                      DepthImage* image) const;
};

DepthRenderer::DepthRenderer() : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  if (impl_->device == nullptr) {
    EmbreeError(nullptr, rtcGetDeviceError(nullptr), "rtcNewDevice failed");
  }
  // A renderer without a device cannot do anything useful; this is an
  // environment fault (broken Embree install or CPU), not a caller error.
  SCN_CHECK(impl_->device != nullptr);
  rtcSetDeviceErrorFunction(impl_->device, EmbreeError, nullptr);
  impl_->scene = rtcNewScene(impl_->device);
  // Robust (watertight) intersection: primary rays through the shared edge of
  // two triangles must not slip through and leave holes in the depth image.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_MEDIUM);
}

DepthRenderer::~DepthRenderer() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

int DepthRenderer::AddMesh(const TriangleMesh& mesh_W) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  // The scene is immutable once rendered (so that Render can be const and
  // thread-safe); adding a mesh afterwards is a programming error.
  SCN_CHECK(!impl_->committed.load(std::memory_order_relaxed));
  const int id = impl_->num_meshes++;
  const int64_t nv = mesh_W.num_vertices(), nf = mesh_W.num_faces();
  if (nf == 0 || nv == 0) return id;  // nothing to hit; the id is still used
  for (int64_t f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t index = mesh_W.faces(f, c);
      SCN_CHECK(index >= 0 && index < nv);
    }
  }

  RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // Buffers created by Embree are padded as its SIMD loads require.
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), size_t(nv)));
  auto* indices = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), size_t(nf)));
  if (vertices == nullptr || indices == nullptr) {  // error already reported
    rtcReleaseGeometry(geom);
    return id;
  }
  for (int64_t i = 0; i < nv; ++i) {
    for (int c = 0; c < 3; ++c) vertices[3 * i + c] = static_cast<float>(mesh_W.vertices(i, c));
  }
  for (int64_t f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) indices[3 * f + c] = static_cast<uint32_t>(mesh_W.faces(f, c));
  }
  rtcCommitGeometry(geom);
  // Attaching by id makes Embree's geomID the segment id.
  rtcAttachGeometryByID(impl_->scene, geom, static_cast<unsigned int>(id));
  rtcReleaseGeometry(geom);  // the scene holds its own reference
  return id;
}

void DepthRenderer::Impl::RenderTileRows(const Camera& camera, int tile_row_begin, int tile_row_end,
                                         DepthImage* image) const {
  const CameraIntrinsics& k = camera.intrinsics;
  const int width = image->width, height = image->height;
  // Ray through pixel centre (u, v) (integer coordinates, as Deproject uses):
  // d_C = ((u - cx) / fx, (v - cy) / fy, 1), so the hit distance t along the
  // unnormalised direction is the camera-frame depth z.
  const Eigen::Matrix3f R_WC = camera.X_WC.linear().cast<float>();
  const Eigen::Vector3f o_W = camera.X_WC.translation().cast<float>();
  const float inv_fx = static_cast<float>(1.0 / k.fx), inv_fy = static_cast<float>(1.0 / k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  const float inf = std::numeric_limits<float>::infinity();

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;

  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[16];
  for (int ty = tile_row_begin; ty < tile_row_end; ++ty) {
    const int v0 = ty * kTile;
    for (int u0 = 0; u0 < width; u0 += kTile) {
      for (int lane = 0; lane < 16; ++lane) {
        const int u = u0 + lane % kTile, v = v0 + lane / kTile;
        const bool inside = u < width && v < height;
        valid[lane] = inside ? -1 : 0;
        const float a = (static_cast<float>(u) - cx) * inv_fx;
        const float b = (static_cast<float>(v) - cy) * inv_fy;
        const Eigen::Vector3f d_W = R_WC.col(0) * a + R_WC.col(1) * b + R_WC.col(2);
        RTCRay16& ray = packet.ray;
        ray.org_x[lane] = o_W.x();
        ray.org_y[lane] = o_W.y();
        ray.org_z[lane] = o_W.z();
        ray.dir_x[lane] = d_W.x();
        ray.dir_y[lane] = d_W.y();
        ray.dir_z[lane] = d_W.z();
        ray.tnear[lane] = 0.0f;
        ray.tfar[lane] = inf;
        ray.time[lane] = 0.0f;
        ray.mask[lane] = 0xFFFFFFFFu;
        ray.id[lane] = static_cast<unsigned int>(lane);
        ray.flags[lane] = 0;
        packet.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, scene, &context, &packet);
      for (int lane = 0; lane < 16; ++lane) {
        if (!valid[lane]) continue;
        const int u = u0 + lane % kTile, v = v0 + lane / kTile;
        const size_t i = size_t(v) * width + u;
        const unsigned int geom = packet.hit.geomID[lane];
        if (geom != RTC_INVALID_GEOMETRY_ID) {
          image->depth[i] = packet.ray.tfar[lane];
          image->segment[i] = static_cast<int32_t>(geom);
        }
      }
    }
  }
}

DepthImage DepthRenderer::Render(const Camera& camera, int threads) const {
  DepthImage image;
  RenderInto(camera, &image, threads);
  return image;
}

void DepthRenderer::RenderInto(const Camera& camera, DepthImage* out, int threads) const {
  SCN_CHECK(out != nullptr);
  DepthImage& image = *out;
  image.width = std::max(0, camera.intrinsics.width);
  image.height = std::max(0, camera.intrinsics.height);
  const size_t n = size_t(image.width) * image.height;
  image.depth.assign(n, 0.0f);
  image.segment.assign(n, -1);
  if (n == 0) return;
  impl_->CommitOnce();

  const int tile_rows = (image.height + kTile - 1) / kTile;
  // One tile row a chunk: the pool hands rows out from a shared counter,
  // which balances empty sky against dense geometry.
  ParallelFor(tile_rows, 1, threads, [&](int64_t b, int64_t e) {
    ScopedFlushDenormals ftz;
    impl_->RenderTileRows(camera, static_cast<int>(b), static_cast<int>(e), &image);
  });
}

int DepthRenderer::num_meshes() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->num_meshes;
}

}  // namespace scn
