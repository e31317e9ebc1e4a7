// The client library's connection handling against a real server on a
// loopback port: UNAVAILABLE is retried with backoff until the server is up,
// and a slow connection handshake is waited for, not abandoned.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "client/collision_client.h"
#include "core/checkers/catalogue.h"
#include "server/service.h"
#include "tests/service/loopback.h"

namespace scn::service {
namespace {

using client::CollisionClient;
using namespace std::chrono_literals;

int FreePort() {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  return ntohs(addr.sin_port);
}

// A TCP relay that accepts at once but forwards nothing, either way, for
// `delay`: to the client the connection is up while the server's HTTP/2
// settings are late, as on a machine too loaded to run the server promptly.
class DelayingRelay {
 public:
  DelayingRelay(int upstream_port, std::chrono::milliseconds delay)
      : upstream_port_(upstream_port), delay_(delay) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    ::listen(listen_fd_, 16);
    socklen_t len = sizeof(addr);
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    acceptor_ = std::thread([this] { AcceptLoop(); });
  }
  ~DelayingRelay() {
    stop_ = true;
    ::shutdown(listen_fd_, SHUT_RDWR);
    acceptor_.join();
    for (auto& t : pumps_) t.join();
    ::close(listen_fd_);
  }
  int port() const { return port_; }
  int connections() const { return connections_; }

 private:
  void AcceptLoop() {
    while (!stop_) {
      const int client = ::accept(listen_fd_, nullptr, nullptr);
      if (client < 0) return;
      ++connections_;
      pumps_.emplace_back([this, client] { Pump(client); });
    }
  }

  // Holds the connection for the delay, then copies bytes both ways until
  // either side closes or the relay stops.
  void Pump(int client) {
    const auto start = std::chrono::steady_clock::now();
    while (!stop_ && std::chrono::steady_clock::now() - start < delay_)
      std::this_thread::sleep_for(5ms);
    const int server = stop_ ? -1 : testing::ConnectLoopback(upstream_port_);
    pollfd fds[2] = {{client, POLLIN, 0}, {server, POLLIN, 0}};
    char buf[16384];
    while (server >= 0 && !stop_) {
      if (::poll(fds, 2, 50) < 0) break;
      bool open = true;
      for (int i = 0; i < 2 && open; ++i) {
        if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        const ssize_t n = ::read(fds[i].fd, buf, sizeof(buf));
        open = n > 0 && ::send(fds[1 - i].fd, buf, n, MSG_NOSIGNAL) == n;
      }
      if (!open) break;
    }
    if (server >= 0) ::close(server);
    ::close(client);
  }

  int upstream_port_;
  std::chrono::milliseconds delay_;
  int listen_fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  std::thread acceptor_;
  std::vector<std::thread> pumps_;  // only the acceptor thread adds to it
};

std::unique_ptr<CollisionServer> StartServer(const std::string& listen) {
  const checkers::CheckerCatalogue& registry = checkers::BuiltinCheckers();
  ServerConfig c;
  c.listen = listen;
  c.metrics_listen = "";
  c.robot = false;
  c.log_requests = false;
  auto s = CollisionServer::Start(c, registry);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? std::move(*s) : nullptr;
}

// The client's reconnect backoff is short (50 ms) so that a restarted
// server is found quickly; the time one connection attempt may take must
// not shrink with it. A handshake that takes 600 ms (far past the backoff)
// is waited for on the first attempt.
TEST(ClientConnection, SlowHandshakeIsWaitedForNotAbandoned) {
  auto server = StartServer("127.0.0.1:0");
  ASSERT_NE(server, nullptr);
  DelayingRelay relay(server->port(), 600ms);
  client::ClientOptions o;
  o.target = "127.0.0.1:" + std::to_string(relay.port());
  o.max_attempts = 1;
  o.deadline = 10s;
  auto client = CollisionClient::Connect(o);
  ASSERT_TRUE(client.ok());
  const auto t0 = std::chrono::steady_clock::now();
  auto info = (*client)->GetServerInfo();
  EXPECT_TRUE(info.ok()) << info.status();
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 550ms);
  EXPECT_EQ(relay.connections(), 1);  // no abandoned attempts before it
}

TEST(ClientRetries, UnavailableIsRetriedWithBackoffUntilTheServerIsUp) {
  const int port = FreePort();
  client::ClientOptions o;
  o.target = "127.0.0.1:" + std::to_string(port);
  o.max_attempts = 30;
  o.initial_backoff = 50ms;
  o.max_backoff = 200ms;
  o.deadline = 20s;
  auto client = CollisionClient::Connect(o);
  ASSERT_TRUE(client.ok());
  // Nobody listens yet: the call keeps retrying until the server appears.
  std::unique_ptr<CollisionServer> server;
  std::thread starter([&] {
    std::this_thread::sleep_for(400ms);
    server = StartServer(o.target);
  });
  const auto t0 = std::chrono::steady_clock::now();
  auto info = (*client)->GetServerInfo();
  const auto waited = std::chrono::steady_clock::now() - t0;
  starter.join();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_GE(waited, 300ms);
  // With few attempts and no server: UNAVAILABLE after the backoffs.
  client::ClientOptions few = o;
  few.target = "127.0.0.1:" + std::to_string(FreePort());
  few.max_attempts = 3;
  few.initial_backoff = 100ms;
  auto none = CollisionClient::Connect(few);
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_EQ((*none)->Health().status().code(), absl::StatusCode::kUnavailable);
  EXPECT_GE(std::chrono::steady_clock::now() - t1, 140ms);  // >= 0.5 * (100 + 200) ms
}

}  // namespace
}  // namespace scn::service
