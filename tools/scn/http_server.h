// A small HTTP/1.1 file server for `scn view`: GET (and HEAD) of a fixed
// table of URL paths, each a file on disk, one connection at a time, every
// response closing its connection. Nothing outside the table is served
// (no directory walk, so no path escapes). For a browser on the same
// machine: bind it to loopback.
#pragma once

#include <atomic>
#include <map>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace scn::tools {

struct ServedFile {
  std::string path;          // on disk
  std::string content_type;  // e.g. "text/html; charset=utf-8"
};

class StaticHttpServer {
 public:
  // Listens on host:port (port 0: any free port). InvalidArgument for a bad
  // host, Unavailable when the port cannot be bound.
  static absl::StatusOr<StaticHttpServer> Listen(const std::string& host, int port,
                                                 std::map<std::string, ServedFile> files);
  StaticHttpServer(StaticHttpServer&& other) noexcept;
  StaticHttpServer& operator=(StaticHttpServer&&) = delete;
  ~StaticHttpServer();

  int port() const { return port_; }
  // Answers requests until `stop` is set (checked at least every 200 ms).
  void Serve(const std::atomic<bool>& stop);

 private:
  StaticHttpServer(int fd, int port, std::map<std::string, ServedFile> files)
      : fd_(fd), port_(port), files_(std::move(files)) {}
  void Answer(int client);

  int fd_ = -1;
  int port_ = 0;
  std::map<std::string, ServedFile> files_;
};

}  // namespace scn::tools
