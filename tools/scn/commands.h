// Subcommands of the `scn` offline tool. Each lives in its own cmd_*.cc and
// registers itself on the root CLI11 app.
#pragma once

#include <CLI/CLI.hpp>

namespace scn::tools {

void RegisterGenerateCommand(CLI::App& app);  // datasets
void RegisterInspectCommand(CLI::App& app);   // dataset statistics
void RegisterRenderCommand(CLI::App& app);    // pictures of pairs
void RegisterDemoCommand(CLI::App& app);      // the main job on built-in defaults
void RegisterBenchDataCommand(CLI::App& app); // generation speed
void RegisterCheckLabelsCommand(CLI::App& app); // FCL labels vs signed distances
void RegisterQueriesToShardsCommand(CLI::App& app);  // labelled planner questions as shards
void RegisterQueryReportCommand(CLI::App& app);  // checker answers vs labels, per kind
void RegisterRobotCommand(CLI::App& app);     // Franka FK / IK / self-collision as JSON
void RegisterModelCommands(CLI::App& app);    // train, eval, model info
void RegisterEngineCommands(CLI::App& app);   // learned checker benchmark
void RegisterBenchGraspsCommand(CLI::App& app);  // grasp benchmark
void RegisterBenchMppiCommand(CLI::App& app);    // MPPI policy-call time
void RegisterBenchTrajectoryCommand(CLI::App& app);  // Table I: every checker side by side
void RegisterBenchRobotCommand(CLI::App& app);  // Panda configurations: every checker
void RegisterBenchPerceptionCommand(CLI::App& app);  // perception time per frame
void RegisterViewCommand(CLI::App& app);  // the episode viewer on loopback

// Exit codes shared by every subcommand.
constexpr int kExitOk = 0;
constexpr int kExitError = 1;
constexpr int kExitUsage = 2;

}  // namespace scn::tools
