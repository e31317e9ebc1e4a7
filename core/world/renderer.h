// Depth rendering by ray casting (Embree). Meshes are added in the world
// frame; each gets an id that DepthImage::segment reports.
#pragma once

#include <memory>

#include "core/geometry/types.h"
#include "core/world/camera.h"

namespace scn {

class DepthRenderer {
 public:
  DepthRenderer();
  ~DepthRenderer();
  DepthRenderer(const DepthRenderer&) = delete;
  DepthRenderer& operator=(const DepthRenderer&) = delete;

  // Adds a mesh given in the world frame; returns its segment id (0, 1, ...).
  // Only before the first Render (the scene is then frozen): a later call,
  // or a face index outside the vertex range, aborts (SCN_CHECK). An empty
  // mesh still takes an id but is never hit. Not to be called concurrently
  // with Render.
  int AddMesh(const TriangleMesh& mesh_W);
  // Renders the committed meshes; thread-safe once meshes are added
  // (the scene is committed lazily on first render). Uses `threads`
  // threads (0: all cores).
  // One ray per pixel through the pixel centre (integer u, v, as Deproject
  // assumes); depth is the hit's camera-frame z in metres (0 and segment -1
  // where nothing is hit). Embree errors are reported on stderr.
  DepthImage Render(const Camera& camera, int threads = 1) const;
  // As Render, into a caller-owned image whose buffers are reused (resized to
  // the camera's width x height), for hot loops.
  void RenderInto(const Camera& camera, DepthImage* image, int threads = 1) const;
  // Number of ids handed out by AddMesh so far.
  int num_meshes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scn
