// A checker as the server holds it: the engine, what ServerInfo shows about
// it, and the robot's links encoded once as objects for configuration
// queries.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/engine/collision_checker.h"

namespace scn::service {

struct LoadedChecker {
  std::string name;
  std::string description;
  std::map<std::string, std::string> metadata;
  std::shared_ptr<const CollisionChecker> checker;
  CheckerCapabilities caps;
  // The Panda's learned links (panda::kLearnedLinks order: link1..link7,
  // hand, leftfinger, rightfinger), each encoded from its link-frame cloud.
  // Empty: this checker does not answer robot queries.
  std::vector<std::shared_ptr<const ObjectEncoding>> robot_links;
  int robot_points_per_link = 0;
};

}  // namespace scn::service
