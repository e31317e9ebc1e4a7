// query-report: how each checker answered the planner's own questions
// (labelled recordings of scn_bench_rearrange --record-queries), per method
// and question kind (core/benchmarks/query_report.h); Markdown and JSON.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "core/benchmarks/query_report.h"
#include "core/common/file_io.h"
#include "core/common/status.h"
#include "core/engine/learned_checker.h"
#include "core/engine/robot_checker.h"
#include "core/planning/configuration_scorer.h"
#include "core/robot/link_geometry.h"
#include "tools/scn/commands.h"

namespace scn::tools {
namespace {

// The learned checker of `model_path` with the built-in link clouds, as
// an in-process scorer would ask it; *planner_threshold: the model's
// planner operating point (0: none).
absl::StatusOr<std::shared_ptr<const RobotCollisionChecker>> RescoringChecker(
    const std::string& model_path, const LearnedCheckerOptions& options, double* planner_threshold,
    std::shared_ptr<const LearnedChecker>* learned_out) {
  SCN_ASSIGN_OR_RETURN(std::unique_ptr<LearnedChecker> loaded,
                       LearnedChecker::Load(model_path, options));
  *planner_threshold = loaded->config().planner_threshold;
  std::shared_ptr<const LearnedChecker> learned = std::move(loaded);
  *learned_out = learned;
  std::shared_ptr<const CollisionChecker> checker = learned;
  SCN_ASSIGN_OR_RETURN(std::unique_ptr<RobotCollisionChecker> robot,
                       RobotCollisionChecker::Create(checker, panda::LinkCollisionModel::BuiltIn()));
  return std::shared_ptr<const RobotCollisionChecker>(std::move(robot));
}

}  // namespace

void RegisterQueryReportCommand(CLI::App& app) {
  struct Args {
    std::string in, json, markdown;
    double threshold = 0;  // 0: the log's scorer threshold, else 0.5
    std::string rescore_model;
    double free_space_margin = -1;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "query-report",
      "per method and question kind: accuracy, false-free rate, precision, recall and AP of the "
      "checker's recorded answers against their ground-truth labels");
  cmd->add_option("--in", args->in,
                  "folder of recordings (<method>/scene-<k>/{questions,labels}.scnq)")
      ->required();
  cmd->add_option("--threshold", args->threshold,
                  "collision iff probability > this (default: each log's scorer threshold, "
                  "else 0.5)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--rescore-model", args->rescore_model,
                  "ask every recorded question again of this learned model (in process, the "
                  "built-in link clouds) and judge its answers instead of the recorded ones "
                  "(default threshold: the model's planner operating point, else its own)");
  cmd->add_option("--free-space-margin", args->free_space_margin,
                  "with --rescore-model: the learned checker's free-space skip margin (m; below "
                  "0: off), to see what it changes in the answers");
  cmd->add_option("--json", args->json, "also write the report as JSON here");
  cmd->add_option("--markdown", args->markdown, "also write the Markdown table here");
  cmd->callback([args, cmd]() {
    benchmarks::QueryReportOptions options;
    if (cmd->count("--threshold") > 0) options.threshold = args->threshold;
    std::shared_ptr<const LearnedChecker> learned;
    if (!args->rescore_model.empty()) {
      double planner_threshold = 0;
      LearnedCheckerOptions lo;
      lo.free_space_margin = args->free_space_margin;
      absl::StatusOr<std::shared_ptr<const RobotCollisionChecker>> robot =
          RescoringChecker(args->rescore_model, lo, &planner_threshold, &learned);
      if (!robot.ok()) {
        std::fprintf(stderr, "query-report: %s\n", robot.status().ToString().c_str());
        std::exit(kExitError);
      }
      // One checker for every recording; each gets a scorer with its own
      // model frame.
      options.rescore = [checker = *robot](const Pose& X_BM)
          -> absl::StatusOr<std::unique_ptr<planning::ConfigurationScorer>> {
        return std::make_unique<planning::InProcessScorer>(checker, X_BM.inverse());
      };
      options.rescore_name = args->rescore_model;
      if (!options.threshold && planner_threshold > 0) options.threshold = planner_threshold;
    }
    const absl::StatusOr<benchmarks::QueryReport> report =
        benchmarks::ReportQueries(args->in, options);
    if (!report.ok()) {
      std::fprintf(stderr, "query-report: %s\n", report.status().ToString().c_str());
      std::exit(kExitError);
    }
    const std::string md = benchmarks::QueryReportMarkdown(*report);
    std::fputs(md.c_str(), stdout);
    if (learned)
      std::printf(
          "\nrescoring: the network scored %lld in-volume poses, the free-space skip (margin %g "
          "m) answered %lld without it\n",
          static_cast<long long>(learned->network_poses()), args->free_space_margin,
          static_cast<long long>(learned->free_space_skips()));
    if (!args->markdown.empty()) {
      if (absl::Status st = WriteFile(args->markdown, md); !st.ok()) {
        std::fprintf(stderr, "query-report: %s\n", st.ToString().c_str());
        std::exit(kExitError);
      }
    }
    if (!args->json.empty()) {
      if (absl::Status st = WriteFile(args->json, benchmarks::QueryReportJson(*report)); !st.ok()) {
        std::fprintf(stderr, "query-report: %s\n", st.ToString().c_str());
        std::exit(kExitError);
      }
    }
    std::exit(kExitOk);
  });
}

}  // namespace scn::tools
