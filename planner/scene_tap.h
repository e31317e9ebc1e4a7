// A ConfigurationScorer that forwards every call unchanged to another and
// shows each scene cloud to a callback on its way (the recorder's
// /service/scene: the cloud the collision service was given, not a
// reconstruction of it). The inner scorer must outlive the tap. It
// overrides every virtual of ConfigurationScorer, so that the inner
// scorer's own implementations (a service's) still answer: one added there
// is forwarded here too.
#pragma once

#include <functional>
#include <string>

#include "core/planning/configuration_scorer.h"

namespace scn::planner {

class SceneTapScorer : public planning::ConfigurationScorer {
 public:
  using OnScene = std::function<void(const float* cloud_B, int64_t n)>;
  SceneTapScorer(planning::ConfigurationScorer* inner, OnScene on_scene)
      : inner_(inner), on_scene_(std::move(on_scene)) {}

  // The callback sees the cloud when the inner scorer accepted it.
  absl::Status SetScene(const float* cloud_B, int64_t n) override;
  absl::StatusOr<planning::ObjectHandle> AddObject(const float* cloud_O, int64_t n) override {
    return inner_->AddObject(cloud_O, n);
  }
  absl::Status ReleaseObject(const planning::ObjectHandle& object) override {
    return inner_->ReleaseObject(object);
  }
  absl::Status ScoreConfigurations(const planning::ConfigurationQuery& query,
                                   RobotResult* result) const override {
    return inner_->ScoreConfigurations(query, result);
  }
  // The inner scorer's trajectory query (a service's cut-at-first-collision
  // one), not the default that interpolates here.
  absl::Status ScoreTrajectories(const planning::TrajectoryScoringQuery& query,
                                 ::scn::TrajectoryResult* result) const override {
    return inner_->ScoreTrajectories(query, result);
  }
  absl::Status ScoreObjectPoses(const planning::ObjectHandle& object, const float* poses_B,
                                int64_t n, float* probabilities,
                                uint8_t* out_of_volume) const override {
    return inner_->ScoreObjectPoses(object, poses_B, n, probabilities, out_of_volume);
  }
  double threshold() const override { return inner_->threshold(); }
  std::string threshold_source() const override { return inner_->threshold_source(); }
  planning::ThresholdOverrides question_thresholds() const override {
    return inner_->question_thresholds();
  }

 private:
  planning::ConfigurationScorer* inner_;
  OnScene on_scene_;
};

}  // namespace scn::planner
