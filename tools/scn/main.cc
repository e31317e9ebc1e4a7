// scn: the offline tool (data generation, inspection, rendering, robot
// utilities, training, evaluation and benchmarks). `scn <command> --help`.
#include <CLI/CLI.hpp>

#include "tools/scn/commands.h"
#ifdef SCN_HAVE_TORCH
#include "core/checkers/torch_learned.h"
#endif

int main(int argc, char** argv) {
#ifdef SCN_HAVE_TORCH
  scn::checkers::InstallTorchLearnedDevices();  // learned:device=cuda / torch-cpu
#endif
  CLI::App app{"scn: SceneCollisionNet offline tool"};
  app.require_subcommand(1);
  scn::tools::RegisterGenerateCommand(app);
  scn::tools::RegisterInspectCommand(app);
  scn::tools::RegisterRenderCommand(app);
  scn::tools::RegisterDemoCommand(app);
  scn::tools::RegisterBenchDataCommand(app);
  scn::tools::RegisterCheckLabelsCommand(app);
  scn::tools::RegisterQueriesToShardsCommand(app);
  scn::tools::RegisterQueryReportCommand(app);
  scn::tools::RegisterRobotCommand(app);
#ifdef SCN_HAVE_TORCH
  scn::tools::RegisterModelCommands(app);
  scn::tools::RegisterEngineCommands(app);
#endif
  scn::tools::RegisterBenchGraspsCommand(app);
  scn::tools::RegisterBenchMppiCommand(app);
  scn::tools::RegisterBenchTrajectoryCommand(app);
  scn::tools::RegisterBenchRobotCommand(app);
  scn::tools::RegisterBenchPerceptionCommand(app);
  scn::tools::RegisterViewCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return scn::tools::kExitOk;
}
