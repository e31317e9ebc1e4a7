// scn_sim_driver: a simulated Franka Panda workcell behind the robot driver
// protocol (scn.robot.v1.RobotDriver, plus scn.robot.v1.SimControl).
// SIGTERM or SIGINT stops it; --bench times one control step and exits.
#include <signal.h>

#include <cstdio>
#include <string>

#include "CLI/CLI.hpp"
#include "sim_driver/driver.h"
#include "spdlog/spdlog.h"

int main(int argc, char** argv) {
  scn::sim_driver::DriverConfig config;
  CLI::App app{"scn_sim_driver: simulated Franka workcell (gRPC scn.robot.v1)"};
  int port = -1;
  std::string log_level = "info";
  bool bench = false;
  int bench_steps = 400;
  app.add_option("--listen", config.listen, "gRPC address (host:port; port 0 picks one)");
  app.add_option("--port", port, "listen on 0.0.0.0:PORT (0 picks one); overrides --listen");
  app.add_option("--port-file", config.port_file, "write grpc=PORT here once listening");
  app.add_option("--objects", config.objects_dir, "directory of object meshes (OBJ, STL, PLY)");
  app.add_option("--robot-meshes", config.workcell.robot_meshes_dir,
                 "robot collision meshes laid out like franka_description (default: built-in)");
  app.add_flag("--stop-on-collision", config.workcell.stop_on_collision,
               "end a motion at its first new contact (default: count and continue)");
  app.add_option("--real-time-factor", config.real_time_factor,
                 "robot seconds per wall second while executing; 0: as fast as possible");
  app.add_option("--control-rate", config.workcell.control_rate_hz, "control rate (Hz)");
  app.add_option("--seed", config.initial_seed, "scene seed served before the first Reset");
  app.add_option("--num-objects", config.initial_objects, "objects in that scene");
  app.add_option("--max-object-width", config.max_object_width,
                 "draw only objects narrower than this (m) some way at rest (0: any)")
      ->capture_default_str();
  app.add_option("--command-timeout-ms", config.command_timeout_ms,
                 "stop a motion whose caller has not read its progress or answered a keepalive "
                 "ping for this long (0: only when the call is cancelled)")
      ->capture_default_str();
  app.add_option("--inject-fault", config.inject_fault,
                 "TESTING: corrupt what the driver reports (depth-nan, depth-inf, depth-zero, "
                 "depth-size, joint-limit)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
  app.add_flag("--bench", bench, "time execute+check of one 50 ms control step and exit");
  app.add_option("--bench-steps", bench_steps, "control steps the benchmark times");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  if (port >= 0) config.listen = "0.0.0.0:" + std::to_string(port);
  if (bench) return scn::sim_driver::RunControlStepBenchmark(config, bench_steps);

  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  auto server = scn::sim_driver::SimDriverServer::Start(config);
  if (!server.ok()) {
    std::fprintf(stderr, "scn_sim_driver: %s\n", server.status().ToString().c_str());
    return 1;
  }
  std::printf("scn_sim_driver listening on port %d\n", (*server)->port());
  std::fflush(stdout);
  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("signal {}: shutting down", sig);
  (*server)->Shutdown();
  (*server)->Wait();
  return 0;
}
