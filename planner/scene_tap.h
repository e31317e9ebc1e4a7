// A ConfigurationScorer that forwards every call unchanged to another and
// shows each scene cloud to a callback on its way (the recorder's
// /service/scene: the cloud the collision service was given, not a
// reconstruction of it). The inner scorer must outlive the tap; every other
// call is ForwardingScorer's, so the inner scorer's own implementations (a
// service's) still answer.
#pragma once

#include <functional>
#include <utility>

#include "core/planning/forwarding_scorer.h"

namespace scn::planner {

class SceneTapScorer : public planning::ForwardingScorer {
 public:
  using OnScene = std::function<void(const float* cloud_B, int64_t n)>;
  SceneTapScorer(planning::ConfigurationScorer* inner, OnScene on_scene)
      : ForwardingScorer(inner), on_scene_(std::move(on_scene)) {}

  // The callback sees the cloud when the inner scorer accepted it.
  absl::Status SetScene(const float* cloud_B, int64_t n) override;

 private:
  OnScene on_scene_;
};

}  // namespace scn::planner
