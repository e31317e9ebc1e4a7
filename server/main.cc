// scn_server: the collision service. Configuration by flags or SCN_*
// environment variables (scn_server --help lists them and the checkers with
// their parameters); SIGTERM or SIGINT drains and exits 0, a second signal
// exits at once. Exit codes: 0 done, 1 cannot start (address taken, model
// unreadable, ...), 2 bad usage (unknown checker, bad parameter value).
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <exception>
#include <string>
#include <thread>

#include "CLI/CLI.hpp"
#include "core/checkers/catalogue.h"
#ifdef SCN_HAVE_TORCH_CHECKER
#include "core/checkers/torch_learned.h"
#endif
#include "server/config.h"
#include "server/service.h"
#include "spdlog/spdlog.h"

int main(int argc, char** argv) {
#ifdef SCN_HAVE_TORCH_CHECKER
  scn::checkers::InstallTorchLearnedDevices();  // learned:device=cuda
#endif
  scn::service::ServerConfig config;
  CLI::App app{"scn_server: SceneCollisionNet collision service (gRPC scn.collision.v1)"};
  scn::service::AddServerFlags(&app, &config);
  bool list_checkers = false;
  app.add_flag("--list-checkers", list_checkers, "print the checkers built in and exit");
  const scn::checkers::CheckerCatalogue& registry = scn::checkers::BuiltinCheckers();
  app.footer(registry.Help());
  CLI11_PARSE(app, argc, argv);

  if (list_checkers) {
    for (const auto& name : registry.Names())
      std::printf("%s\t%s\n", name.c_str(), registry.Description(name).c_str());
    return 0;
  }

  spdlog::set_level(spdlog::level::from_str(config.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  // Signals are taken by one thread with sigwait; block them everywhere
  // else before any thread starts.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  absl::StatusOr<std::unique_ptr<scn::service::CollisionServer>> server =
      absl::InternalError("not started");
  try {
    server = scn::service::CollisionServer::Start(config, registry);
  } catch (const std::exception& e) {  // a bug: every caller error is a Status
    spdlog::critical("cannot start: unexpected exception: {}", e.what());
    return 1;
  }
  if (!server.ok()) {
    spdlog::critical("cannot start: {}", server.status().ToString());
    const absl::StatusCode code = server.status().code();
    return code == absl::StatusCode::kInvalidArgument || code == absl::StatusCode::kNotFound ? 2
                                                                                             : 1;
  }

  std::thread signal_thread([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    spdlog::info("signal {}: shutting down", sig);
    std::thread second([&] {
      int again = 0;
      sigwait(&signals, &again);
      spdlog::warn("second signal {}: exiting now", again);
      std::_Exit(2);
    });
    second.detach();
    (*server)->Shutdown();
  });
  (*server)->Wait();
  signal_thread.join();
  server->reset();
  spdlog::info("exit");
  return 0;
}
