#include "server/metrics_http.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <vector>

#include "absl/strings/str_cat.h"
#include "spdlog/spdlog.h"

namespace scn::service {
namespace {

using Clock = std::chrono::steady_clock;
constexpr size_t kMaxRequestBytes = 8192;

std::string Response(int code, const char* reason, const char* content_type,
                     const std::string& body) {
  return absl::StrCat("HTTP/1.1 ", code, " ", reason, "\r\nContent-Type: ", content_type,
                      "\r\nContent-Length: ", body.size(), "\r\nConnection: close\r\n\r\n", body);
}

}  // namespace

struct MetricsHttpServer::Connection {
  int fd = -1;
  Clock::time_point accepted;
  Clock::time_point deadline;  // of the request, then of the response
  bool writing = false;
  std::string in;
  std::string out;
  size_t sent = 0;
};

absl::StatusOr<std::unique_ptr<MetricsHttpServer>> MetricsHttpServer::Start(
    const std::string& host, int port, const MetricsHttpOptions& options,
    std::function<std::string()> render_metrics, std::function<bool()> serving) {
  if (options.max_connections < 1 || options.request_timeout_ms < 1)
    return absl::InvalidArgumentError(
        "metrics endpoint: connections and request timeout must be at least 1");
  std::unique_ptr<MetricsHttpServer> s(new MetricsHttpServer());
  s->options_ = options;
  s->render_ = std::move(render_metrics);
  s->serving_ = std::move(serving);

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* res = nullptr;
  const std::string port_str = std::to_string(port);
  const int gai =
      ::getaddrinfo(host.empty() ? nullptr : host.c_str(), port_str.c_str(), &hints, &res);
  if (gai != 0)
    return absl::InvalidArgumentError(
        absl::StrCat("metrics address ", host, ":", port, ": ", gai_strerror(gai)));
  int fd = -1;
  std::string last_error;
  for (addrinfo* ai = res; ai != nullptr; ai = ai->ai_next) {
    fd = ::socket(ai->ai_family, ai->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, ai->ai_protocol);
    if (fd < 0) continue;
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    if (::bind(fd, ai->ai_addr, ai->ai_addrlen) == 0 && ::listen(fd, 512) == 0) break;
    last_error = std::strerror(errno);
    ::close(fd);
    fd = -1;
  }
  ::freeaddrinfo(res);
  if (fd < 0)
    return absl::UnavailableError(
        absl::StrCat("cannot listen for metrics on ", host, ":", port, ": ", last_error));
  sockaddr_storage bound{};
  socklen_t len = sizeof(bound);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  s->port_ = bound.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port)
                                         : ntohs(reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  s->listen_fd_ = fd;
  if (::pipe2(s->wake_, O_CLOEXEC) != 0) {
    ::close(fd);
    return absl::InternalError("pipe2 failed");
  }
  s->thread_ = std::thread([p = s.get()] { p->Loop(); });
  return s;
}

MetricsHttpServer::~MetricsHttpServer() { Stop(); }

void MetricsHttpServer::Stop() {
  if (stopped_.exchange(true)) return;
  const char b = 1;
  if (wake_[1] >= 0) (void)!::write(wake_[1], &b, 1);
  if (thread_.joinable()) thread_.join();
  for (int fd : {listen_fd_, wake_[0], wake_[1]})
    if (fd >= 0) ::close(fd);
}

void MetricsHttpServer::Loop() {
  std::vector<std::unique_ptr<Connection>> conns;
  std::vector<pollfd> fds;
  const auto timeout = std::chrono::milliseconds(options_.request_timeout_ms);
  while (!stopped_.load()) {
    // Drop connections past their deadline.
    const Clock::time_point now = Clock::now();
    for (auto& c : conns)
      if (c->deadline <= now) {
        ::close(c->fd);
        c.reset();
      }
    conns.erase(std::remove(conns.begin(), conns.end(), nullptr), conns.end());

    fds.clear();
    fds.push_back({wake_[0], POLLIN, 0});
    fds.push_back({listen_fd_, POLLIN, 0});
    Clock::time_point next = now + timeout;
    for (const auto& c : conns) {
      fds.push_back({c->fd, static_cast<short>(c->writing ? POLLOUT : POLLIN), 0});
      next = std::min(next, c->deadline);
    }
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next - now).count();
    const int r = ::poll(fds.data(), fds.size(), static_cast<int>(std::max<int64_t>(wait, 0) + 1));
    if (r < 0) {
      if (errno == EINTR) continue;
      spdlog::error("metrics endpoint: poll failed: {}", std::strerror(errno));
      break;
    }
    if (fds[0].revents != 0) break;
    for (size_t i = 2; i < fds.size(); ++i) {
      if (fds[i].revents == 0) continue;
      Connection* c = conns[i - 2].get();
      const bool done = c->writing ? Write(c) : Read(c);
      if (done) {
        ::close(c->fd);
        conns[i - 2].reset();
      } else if (c->writing && c->sent == 0) {
        c->deadline = Clock::now() + timeout;  // the response gets its own deadline
      }
    }
    conns.erase(std::remove(conns.begin(), conns.end(), nullptr), conns.end());
    if (fds[1].revents & POLLIN) {
      for (;;) {
        const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
        if (fd < 0) break;
        if (static_cast<int>(conns.size()) >= options_.max_connections) {
          // Full: the oldest connection makes room, so idle floods cannot
          // lock new clients out.
          auto oldest = std::min_element(conns.begin(), conns.end(), [](const auto& a, const auto& b) {
            return a->accepted < b->accepted;
          });
          ::close((*oldest)->fd);
          conns.erase(oldest);
        }
        auto c = std::make_unique<Connection>();
        c->fd = fd;
        c->accepted = Clock::now();
        c->deadline = c->accepted + timeout;
        conns.push_back(std::move(c));
      }
    }
  }
  for (auto& c : conns) ::close(c->fd);
}

bool MetricsHttpServer::Read(Connection* c) {
  char buf[2048];
  for (;;) {
    const ssize_t n = ::recv(c->fd, buf, sizeof(buf), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return false;
    if (n <= 0) return true;  // closed or failed before a whole request
    c->in.append(buf, static_cast<size_t>(n));
    if (c->in.find("\r\n\r\n") != std::string::npos) break;
    if (c->in.size() > kMaxRequestBytes) {
      c->out = Response(431, "Request Header Fields Too Large", "text/plain", "too large\n");
      c->writing = true;
      return Write(c);
    }
  }
  c->out = Respond(c->in.substr(0, c->in.find("\r\n")));
  c->in.clear();
  c->writing = true;
  return Write(c);
}

bool MetricsHttpServer::Write(Connection* c) {
  while (c->sent < c->out.size()) {
    const ssize_t w =
        ::send(c->fd, c->out.data() + c->sent, c->out.size() - c->sent, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return false;
    if (w <= 0) return true;
    c->sent += static_cast<size_t>(w);
  }
  return true;
}

std::string MetricsHttpServer::Respond(const std::string& line) const {
  const size_t sp1 = line.find(' ');
  const size_t sp2 = sp1 == std::string::npos ? std::string::npos : line.find(' ', sp1 + 1);
  if (sp1 == std::string::npos || sp2 == std::string::npos)
    return Response(400, "Bad Request", "text/plain", "bad request\n");
  const std::string method = line.substr(0, sp1);
  std::string path = line.substr(sp1 + 1, sp2 - sp1 - 1);
  path = path.substr(0, path.find('?'));
  if (method != "GET" && method != "HEAD")
    return Response(405, "Method Not Allowed", "text/plain", "GET only\n");
  std::string out;
  try {
    if (path == "/metrics") {
      out = Response(200, "OK", "text/plain; version=0.0.4; charset=utf-8", render_());
    } else if (path == "/healthz" || path == "/") {
      out = serving_() ? Response(200, "OK", "text/plain", "ok\n")
                       : Response(503, "Service Unavailable", "text/plain", "draining\n");
    } else {
      out = Response(404, "Not Found", "text/plain", "try /metrics or /healthz\n");
    }
  } catch (const std::exception& e) {
    spdlog::error("metrics endpoint: {}", e.what());
    out = Response(500, "Internal Server Error", "text/plain", "error\n");
  }
  if (method == "HEAD") out = out.substr(0, out.find("\r\n\r\n") + 4);
  return out;
}

}  // namespace scn::service
