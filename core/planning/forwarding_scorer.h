// The base of every scorer that stands in front of another (a recorder, a
// timer, a tap): each virtual of ConfigurationScorer forwarded unchanged to
// the inner scorer, so that a decorator overrides only what it adds and a
// virtual added to the interface reaches the inner scorer's own
// implementation (a service's cut-at-first-collision trajectory query, a
// model's per-question thresholds) without every decorator having to learn
// of it. The inner scorer must outlive the decorator.
#pragma once

#include <string>

#include "core/planning/configuration_scorer.h"

namespace scn::planning {

class ForwardingScorer : public ConfigurationScorer {
 public:
  explicit ForwardingScorer(ConfigurationScorer* inner) : inner_(inner) {}

  absl::Status SetScene(const float* cloud_B, int64_t n) override {
    return inner_->SetScene(cloud_B, n);
  }
  absl::StatusOr<ObjectHandle> AddObject(const float* cloud_O, int64_t n) override {
    return inner_->AddObject(cloud_O, n);
  }
  absl::Status ReleaseObject(const ObjectHandle& object) override {
    return inner_->ReleaseObject(object);
  }
  absl::Status ScoreConfigurations(const ConfigurationQuery& query,
                                   RobotResult* result) const override {
    return inner_->ScoreConfigurations(query, result);
  }
  absl::Status ScoreTrajectories(const TrajectoryScoringQuery& query,
                                 TrajectoryResult* result) const override {
    return inner_->ScoreTrajectories(query, result);
  }
  absl::Status ScoreObjectPoses(const ObjectHandle& object, const float* poses_B, int64_t n,
                                float* probabilities, uint8_t* out_of_volume) const override {
    return inner_->ScoreObjectPoses(object, poses_B, n, probabilities, out_of_volume);
  }
  double threshold() const override { return inner_->threshold(); }
  std::string threshold_source() const override { return inner_->threshold_source(); }
  ThresholdOverrides question_thresholds() const override { return inner_->question_thresholds(); }

 protected:
  ConfigurationScorer* inner() const { return inner_; }

 private:
  ConfigurationScorer* inner_;
};

}  // namespace scn::planning
