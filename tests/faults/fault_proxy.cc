// scn_fault_proxy: a loopback TCP proxy that makes a link slow or stalled,
// for the fault-injection tests. Every chunk read from one side is written
// to the other `--latency-ms` +- `--jitter-ms` (uniform, seeded) later, in
// order; SIGUSR1 stalls both directions of every connection for
// `--stall-ms` (nothing forwarded, nothing dropped: the bytes wait). It
// listens on 127.0.0.1 (port picked by the kernel, written to --port-file as
// "grpc=PORT") and forwards to --upstream HOST:PORT.
//
// One reader and one writer thread per direction per connection: a delayed
// chunk never holds up reading, as a slow network link does not.
#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <signal.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>

#include "CLI/CLI.hpp"

namespace {

using Clock = std::chrono::steady_clock;

std::atomic<int64_t> g_stall_until_ns{0};  // CLOCK_MONOTONIC, as steady_clock on Linux
int64_t g_stall_ns = 0;

int64_t NowNs() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return int64_t{t.tv_sec} * 1000000000 + t.tv_nsec;
}

void OnStallSignal(int) { g_stall_until_ns.store(NowNs() + g_stall_ns); }

struct Delay {
  double latency_ms = 0, jitter_ms = 0;
  uint64_t seed = 1;
};

// One direction: chunks in read order, each with the time it may leave.
class Pipe {
 public:
  Pipe(int from, int to, const Delay& delay, uint64_t seed)
      : from_(from), to_(to), delay_(delay), rng_(seed) {}

  void Run() {
    std::thread writer([this] { WriteLoop(); });
    ReadLoop();
    writer.join();
  }

 private:
  struct Chunk {
    int64_t due_ns;
    std::string bytes;  // empty: end of stream
  };

  void ReadLoop() {
    char buf[16384];
    int64_t last_due = 0;
    std::uniform_real_distribution<double> jitter(-delay_.jitter_ms, delay_.jitter_ms);
    while (true) {
      const ssize_t n = ::read(from_, buf, sizeof(buf));
      const double ms = std::max(0.0, delay_.latency_ms + jitter(rng_));
      // Never before the previous chunk: TCP keeps order.
      last_due = std::max(last_due, NowNs() + static_cast<int64_t>(ms * 1e6));
      std::lock_guard<std::mutex> lock(mu_);
      queue_.push_back({last_due, n > 0 ? std::string(buf, static_cast<size_t>(n)) : ""});
      cv_.notify_one();
      if (n <= 0) return;
    }
  }

  void WriteLoop() {
    while (true) {
      Chunk c;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [this] { return !queue_.empty(); });
        c = std::move(queue_.front());
        queue_.pop_front();
      }
      while (true) {
        const int64_t wait = std::max(c.due_ns, g_stall_until_ns.load()) - NowNs();
        if (wait <= 0) break;
        std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<int64_t>(wait, 5000000)));
      }
      if (c.bytes.empty()) break;
      size_t off = 0;
      while (off < c.bytes.size()) {
        const ssize_t w = ::send(to_, c.bytes.data() + off, c.bytes.size() - off, MSG_NOSIGNAL);
        if (w <= 0) {
          Close();
          return;
        }
        off += static_cast<size_t>(w);
      }
    }
    Close();
  }

  // Either side gone: the whole connection goes, as a reset link would.
  void Close() {
    ::shutdown(to_, SHUT_RDWR);
    ::shutdown(from_, SHUT_RDWR);
  }

  int from_, to_;
  Delay delay_;
  std::mt19937_64 rng_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Chunk> queue_;
};

int ConnectTo(const std::string& host, const std::string& port) {
  addrinfo hints{}, *res = nullptr;
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  if (::getaddrinfo(host.c_str(), port.c_str(), &hints, &res) != 0) return -1;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (::connect(fd, res->ai_addr, res->ai_addrlen) != 0) {
    ::close(fd);
    ::freeaddrinfo(res);
    return -1;
  }
  ::freeaddrinfo(res);
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  return fd;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scn_fault_proxy: a loopback TCP proxy adding latency, jitter and stalls"};
  std::string upstream, port_file;
  Delay delay;
  double stall_ms = 2000;
  app.add_option("--upstream", upstream, "HOST:PORT to forward to")->required();
  app.add_option("--port-file", port_file, "write grpc=PORT here once listening")->required();
  app.add_option("--latency-ms", delay.latency_ms, "added one-way latency (ms)");
  app.add_option("--jitter-ms", delay.jitter_ms, "uniform jitter around it (+- ms)");
  app.add_option("--stall-ms", stall_ms, "how long SIGUSR1 stalls every connection (ms)");
  app.add_option("--seed", delay.seed, "jitter seed");
  CLI11_PARSE(app, argc, argv);
  const size_t colon = upstream.rfind(':');
  if (colon == std::string::npos || delay.latency_ms < 0 || delay.jitter_ms < 0 ||
      delay.jitter_ms > delay.latency_ms || stall_ms < 0) {
    std::fprintf(stderr, "scn_fault_proxy: need --upstream HOST:PORT, 0 <= jitter <= latency\n");
    return 2;
  }
  g_stall_ns = static_cast<int64_t>(stall_ms * 1e6);
  struct sigaction action {};
  action.sa_handler = OnStallSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &action, nullptr);

  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(addr);
  if (::bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 ||
      ::listen(listener, 64) != 0 ||
      ::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    std::perror("scn_fault_proxy: listen");
    return 1;
  }
  {
    std::ofstream out(port_file + ".tmp");
    out << "grpc=" << ntohs(addr.sin_port) << "\n";
  }
  std::rename((port_file + ".tmp").c_str(), port_file.c_str());
  std::printf("scn_fault_proxy: 127.0.0.1:%d -> %s, latency %.1f +- %.1f ms, stall %.0f ms\n",
              ntohs(addr.sin_port), upstream.c_str(), delay.latency_ms, delay.jitter_ms, stall_ms);
  std::fflush(stdout);
  uint64_t connections = 0;
  while (true) {
    const int client = ::accept(listener, nullptr, nullptr);
    if (client < 0) continue;
    const int server = ConnectTo(upstream.substr(0, colon), upstream.substr(colon + 1));
    if (server < 0) {
      ::close(client);
      continue;
    }
    const int one = 1;
    ::setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    ++connections;
    std::printf("scn_fault_proxy: connection %llu\n", static_cast<unsigned long long>(connections));
    std::fflush(stdout);
    const uint64_t seed = delay.seed * 1000003 + connections * 2;
    std::thread([client, server, delay, seed] {
      Pipe up(client, server, delay, seed), down(server, client, delay, seed + 1);
      std::thread t([&down] { down.Run(); });
      up.Run();
      t.join();
      ::close(client);
      ::close(server);
    }).detach();
  }
}
