// query-report: how each checker answered the planner's own questions
// (labelled recordings of scn_bench_rearrange --record-queries), per method
// and question kind (core/benchmarks/query_report.h); Markdown and JSON.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "core/benchmarks/query_report.h"
#include "core/common/file_io.h"
#include "tools/scn/commands.h"

namespace scn::tools {

void RegisterQueryReportCommand(CLI::App& app) {
  struct Args {
    std::string in, json, markdown;
    double threshold = 0;  // 0: the log's scorer threshold, else 0.5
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
  cmd->add_option("--json", args->json, "also write the report as JSON here");
  cmd->add_option("--markdown", args->markdown, "also write the Markdown table here");
  cmd->callback([args, cmd]() {
    benchmarks::QueryReportOptions options;
    if (cmd->count("--threshold") > 0) options.threshold = args->threshold;
    const absl::StatusOr<benchmarks::QueryReport> report =
        benchmarks::ReportQueries(args->in, options);
    if (!report.ok()) {
      std::fprintf(stderr, "query-report: %s\n", report.status().ToString().c_str());
      std::exit(kExitError);
    }
    const std::string md = benchmarks::QueryReportMarkdown(*report);
    std::fputs(md.c_str(), stdout);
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
