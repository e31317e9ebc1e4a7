// scn_sim_driver's server: the scn.robot.v1 RobotDriver and SimControl
// services over one simulated workcell, with grpc.health.v1 and server
// reflection. A thin adapter: every rule lives in core/sim.
#pragma once

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/sim/workcell.h"

namespace scn::sim_driver {

struct DriverConfig {
  std::string listen = "0.0.0.0:50061";
  std::string port_file;  // "grpc=PORT" is written here once listening
  // Robot time per wall-clock second while executing (1: real time, as a
  // robot; 0: as fast as the simulator runs).
  double real_time_factor = 1.0;
  std::string objects_dir;  // user meshes for Reset(scene = "user")
  sim::WorkcellOptions workcell;
  uint64_t initial_seed = 0;  // the scene served before the first Reset
  int initial_objects = 10;
  // Scenes draw only objects a Franka hand can close on: narrower than its
  // 8 cm opening less 5 mm in some horizontal direction (0: any object).
  double max_object_width = 0.075;
  // The command watchdog (libfranka stops on lost communication): a motion
  // whose caller does not read its progress for this long, or whose
  // connection stops answering keepalive pings for this long, is stopped
  // (ms; 0: only a cancelled call stops it).
  int command_timeout_ms = 200;
  // A fault injected into what the driver reports (sim_driver/faults.h);
  // "" none.
  std::string inject_fault;
};

class SimDriverServer {
 public:
  // Builds the workcell and listens. Errors: the workcell's status,
  // Unavailable when the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<SimDriverServer>> Start(const DriverConfig& config);
  ~SimDriverServer();
  int port() const;
  // Health NOT_SERVING, then stops taking calls; running streams end.
  void Shutdown();
  void Wait();

 private:
  struct Impl;
  explicit SimDriverServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The benchmark: one 50 ms control step (execute and check) on a seeded
// scene, timed over `steps` steps; prints a table and returns 0.
int RunControlStepBenchmark(const DriverConfig& config, int steps);

}  // namespace scn::sim_driver
