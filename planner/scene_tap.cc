#include "planner/scene_tap.h"

namespace scn::planner {

absl::Status SceneTapScorer::SetScene(const float* cloud_B, int64_t n) {
  absl::Status s = ForwardingScorer::SetScene(cloud_B, n);
  if (s.ok() && on_scene_) on_scene_(cloud_B, n);
  return s;
}

}  // namespace scn::planner
