#include "tools/scn/http_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"

namespace scn::tools {
namespace {

bool SendAll(int fd, const char* p, size_t n) {
  while (n > 0) {
    const ssize_t w = ::send(fd, p, n, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

void Respond(int fd, int code, const char* reason, const std::string& type,
             const std::string& body, bool head) {
  const std::string header = absl::StrCat("HTTP/1.1 ", code, " ", reason, "\r\nContent-Type: ", type,
                                          "\r\nContent-Length: ", body.size(),
                                          "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n");
  if (SendAll(fd, header.data(), header.size()) && !head) SendAll(fd, body.data(), body.size());
}

}  // namespace

absl::StatusOr<StaticHttpServer> StaticHttpServer::Listen(const std::string& host, int port,
                                                          std::map<std::string, ServedFile> files) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (port < 0 || port > 65535 || ::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1)
    return absl::InvalidArgumentError(absl::StrCat("scn view: bad address ", host, ":", port));
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return absl::UnavailableError(absl::StrCat("scn view: socket: ", std::strerror(errno)));
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 || ::listen(fd, 16) != 0) {
    const std::string err = std::strerror(errno);
    ::close(fd);
    return absl::UnavailableError(absl::StrCat("scn view: cannot listen on ", host, ":", port, ": ", err));
  }
  socklen_t len = sizeof(addr);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  return StaticHttpServer(fd, ntohs(addr.sin_port), std::move(files));
}

StaticHttpServer::StaticHttpServer(StaticHttpServer&& other) noexcept
    : fd_(other.fd_), port_(other.port_), files_(std::move(other.files_)) {
  other.fd_ = -1;
}

StaticHttpServer::~StaticHttpServer() {
  if (fd_ >= 0) ::close(fd_);
}

void StaticHttpServer::Serve(const std::atomic<bool>& stop) {
  while (!stop.load()) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 200) <= 0) continue;
    const int client = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    // A client that sends nothing does not hold the server for long.
    timeval timeout{5, 0};
    ::setsockopt(client, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
    Answer(client);
    ::close(client);
  }
}

void StaticHttpServer::Answer(int client) {
  // The request head, up to its blank line (8 KiB at most; a body is ignored).
  std::string head;
  char buf[2048];
  while (head.find("\r\n\r\n") == std::string::npos && head.size() < 8192) {
    const ssize_t r = ::recv(client, buf, sizeof(buf), 0);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return;
    head.append(buf, static_cast<size_t>(r));
  }
  std::istringstream line(head.substr(0, head.find("\r\n")));
  std::string method, target;
  line >> method >> target;
  const bool is_head = method == "HEAD";
  if (method != "GET" && !is_head) {
    Respond(client, 405, "Method Not Allowed", "text/plain", "GET only\n", false);
    return;
  }
  const std::string path = target.substr(0, target.find('?'));
  auto it = files_.find(path == "/" ? "/index.html" : path);
  if (it == files_.end()) {
    Respond(client, 404, "Not Found", "text/plain", "not found\n", is_head);
    return;
  }
  std::ifstream in(it->second.path, std::ios::binary);
  if (!in) {
    Respond(client, 500, "Internal Server Error", "text/plain",
            absl::StrCat("cannot read ", it->second.path, "\n"), is_head);
    return;
  }
  std::ostringstream body;
  body << in.rdbuf();
  Respond(client, 200, "OK", it->second.content_type, body.str(), is_head);
}

}  // namespace scn::tools
