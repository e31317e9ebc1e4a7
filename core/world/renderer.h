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
  int AddMesh(const TriangleMesh& mesh_W);
  // Renders the committed meshes; thread-safe once meshes are added
  // (the scene is committed lazily on first render). Uses `threads`
  // threads (0: all cores).
  DepthImage Render(const Camera& camera, int threads = 1) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scn
