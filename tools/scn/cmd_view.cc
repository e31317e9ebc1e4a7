// scn view FILE.mcap: the episode viewer (viewer/, bundled at build time)
// and one recording served on loopback, for a browser on this machine:
//   scn view demo/episode.mcap   ->  open http://127.0.0.1:PORT/?file=episode.mcap
// Ctrl-C stops it. The same page opens a file from disk without a server
// (BUILD/viewer/index.html, its file button).
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "tools/scn/commands.h"
#include "tools/scn/http_server.h"

namespace scn::tools {
namespace {

std::atomic<bool> g_view_stop{false};

int RunView(const std::string& episode, const std::string& viewer_dir, const std::string& host,
            int port, const std::string& port_file) {
  namespace fs = std::filesystem;
  if (!fs::is_regular_file(episode)) {
    std::fprintf(stderr, "scn view: no file %s\n", episode.c_str());
    return kExitUsage;
  }
  for (const char* f : {"index.html", "viewer.js"}) {
    if (!fs::is_regular_file(fs::path(viewer_dir) / f)) {
      std::fprintf(stderr,
                   "scn view: %s/%s is missing: build the viewer (the scn_viewer target; it needs "
                   "esbuild and viewer/node_modules from scripts/install_deps.sh) or pass --viewer\n",
                   viewer_dir.c_str(), f);
      return kExitError;
    }
  }
  std::map<std::string, ServedFile> files = {
      {"/index.html", {viewer_dir + "/index.html", "text/html; charset=utf-8"}},
      {"/viewer.js", {viewer_dir + "/viewer.js", "text/javascript; charset=utf-8"}},
      {"/episode.mcap", {episode, "application/octet-stream"}},
  };
  auto server = StaticHttpServer::Listen(host, port, std::move(files));
  if (!server.ok()) {
    std::fprintf(stderr, "%s\n", std::string(server.status().message()).c_str());
    return kExitError;
  }
  if (!port_file.empty()) {
    std::ofstream(port_file) << "http=" << server->port() << "\n";
  }
  struct sigaction action {};
  action.sa_handler = [](int) { g_view_stop.store(true); };
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::printf("scn view: %s at http://%s:%d/?file=episode.mcap (Ctrl-C stops)\n", episode.c_str(),
              host.c_str(), server->port());
  std::fflush(stdout);
  server->Serve(g_view_stop);
  return kExitOk;
}

}  // namespace

void RegisterViewCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "view", "serve the episode viewer and one recording (scn_planner --record) on loopback");
  auto episode = std::make_shared<std::string>();
  auto viewer = std::make_shared<std::string>(SCN_VIEWER_DIR);
  auto host = std::make_shared<std::string>("127.0.0.1");
  auto port = std::make_shared<int>(8080);
  auto port_file = std::make_shared<std::string>();
  cmd->add_option("episode", *episode, "the recording (.mcap)")->required();
  cmd->add_option("--viewer", *viewer, "the built viewer (index.html, viewer.js)")
      ->capture_default_str();
  cmd->add_option("--host", *host, "address to listen on (a browser on this machine: loopback)")
      ->capture_default_str();
  cmd->add_option("--port", *port, "port (0: any free one)")->capture_default_str();
  cmd->add_option("--port-file", *port_file, "write 'http=PORT' here once listening");
  cmd->callback([=] {
    const int code = RunView(*episode, *viewer, *host, *port, *port_file);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace scn::tools
