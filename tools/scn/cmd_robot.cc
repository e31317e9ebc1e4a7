#include "tools/scn/commands.h"

namespace scn::tools {
void RegisterRobotCommand(CLI::App& app) { (void)app; }
}  // namespace scn::tools
