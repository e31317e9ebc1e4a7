// A checker as the server holds it: the engine, what ServerInfo shows about
// it, and the robot-query adapter over it (the Panda's links encoded once).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/engine/collision_checker.h"
#include "core/engine/robot_checker.h"

namespace scn::service {

struct LoadedChecker {
  std::string name;
  std::string description;
  std::map<std::string, std::string> metadata;
  std::shared_ptr<const CollisionChecker> checker;
  CheckerCapabilities caps;
  // Panda configuration queries over `checker`; null: this checker does not
  // answer robot queries.
  std::shared_ptr<const RobotCollisionChecker> robot;
};

}  // namespace scn::service
