#include "tools/scn/commands.h"

namespace scn::tools {
void RegisterModelCommands(CLI::App& app) { (void)app; }
}  // namespace scn::tools
