// The planner's recorded questions asked again of another checker: a
// recording made with one model (or one checker) replayed through a
// ConfigurationScorer, so that a new model is judged on exactly the
// questions the planner asked, kind by kind (query_report.h), without
// running episodes. What it cannot say is how the episodes would have gone
// with the new answers: the planner would have asked other questions.
//
// Frames and layouts as in query_log.h: scenes and poses in B, objects in
// their own frame O, joints in radians.
#pragma once

#include "absl/status/statusor.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/query_log.h"

namespace scn::benchmarks {

// A copy of `log` with every pose and configuration question's
// probabilities and out-of-volume flags replaced by `scorer`'s answers: the
// scene each question names is set before it (questions in id order, a
// scene set again only when it changes) and each recorded object added
// once; configuration questions also get the scorer's per-link answers
// (ConfigQuestion::link_probabilities). The info record's threshold
// becomes the scorer's. The scorer's
// errors (naming the question); FailedPrecondition for a question that
// names a scene or an object the log does not hold.
absl::StatusOr<planning::QueryLog> RescoreQuestions(const planning::QueryLog& log,
                                                    planning::ConfigurationScorer& scorer);

}  // namespace scn::benchmarks
