// xvert_pil_bridge: the host side of the processor-in-the-loop bench. The
// HIL server talks to it over UDP exactly as to the board or to
// xvert_fc_emulator; it carries every datagram, COBS-framed
// (xvert/link/cobs.hpp), to the emulated nRF51's UART (QEMU's `microbit`
// machine running controllers/pil/pil_fc.cpp, its serial port a Unix
// socket chardev), and every frame the image sends back as one datagram to
// the datagram's source.
//
//   server --UDP--> bridge --COBS(datagram) 0x00--> QEMU UART0 --> image
//   server <--UDP-- bridge <--COBS(reply) 0x00---- QEMU UART0 <-- image
//
// The bridge does not decode the FC-link messages: the image does, and
// answers or drops as the board does; the bridge counts what passes and
// frames that do not unstuff. One thread, poll() on both sockets. It writes
// a frame to the UART socket whole (blocking, 98 bytes at most) and reads
// whatever is there.
//
// --record FILE writes every forwarded datagram and every reply, in order,
// as lines "D <hex>" and "U <hex>" (the FC-link bytes, unframed), for an
// offline comparison with another FC (xvert_fc_replay).
// --stats-json FILE: counters and the bridge round trip (datagram received
// -> its reply sent) at the end.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include <CLI/CLI.hpp>

#include "xvert/link/cobs.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/latency_histogram.hpp"

namespace {

namespace link = xvert::link;
namespace rt = xvert::rt;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnSignal(int) { g_stop = 1; }

constexpr std::size_t kRxCapacity = 2048;
constexpr std::size_t kFrameCapacity = link::CobsMaxEncodedSize(kRxCapacity);

// Connects to QEMU's Unix socket chardev, retrying until timeout_ms (QEMU
// may still be starting). Returns the fd or -1.
int ConnectUart(const std::string& path, int timeout_ms, std::string* err) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.size() >= sizeof a.sun_path) {
    *err = "socket path too long: " + path;
    return -1;
  }
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  const std::int64_t end = rt::MonotonicNs() + std::int64_t{timeout_ms} * 1'000'000;
  for (;;) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
      *err = std::string("socket: ") + std::strerror(errno);
      return -1;
    }
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) return fd;
    const int e = errno;
    ::close(fd);
    if (rt::MonotonicNs() >= end || g_stop != 0) {
      *err = "connect " + path + ": " + std::strerror(e);
      return -1;
    }
    ::usleep(20'000);
  }
}

bool WriteAll(int fd, const std::uint8_t* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::send(fd, p, n, MSG_NOSIGNAL);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

void RecordLine(std::FILE* f, char dir, const std::uint8_t* p, std::size_t n) {
  if (f == nullptr) return;
  std::fputc(dir, f);
  std::fputc(' ', f);
  for (std::size_t i = 0; i < n; ++i) std::fprintf(f, "%02x", p[i]);
  std::fputc('\n', f);
}

struct Stats {
  std::uint64_t datagrams = 0;     // forwarded to the UART
  std::uint64_t frames_back = 0;   // frames from the UART that unstuffed
  std::uint64_t bad_frames = 0;    // frames from the UART that did not
  std::uint64_t replies = 0;       // sent to the server
  std::uint64_t send_failed = 0;
  std::uint64_t unanswered = 0;    // datagrams the image did not answer before the next one
  rt::LatencyHistogram bridge_rtt_ns;  // datagram received -> reply sent
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"xvert_pil_bridge: the rig's FC-link UDP <-> COBS frames on the emulated nRF51's UART (QEMU microbit)"};
  std::string bind = "127.0.0.1", server, uart, record, stats_json;
  int port = link::kDefaultFcPort;
  int connect_timeout_ms = 5000;
  double duration_s = 0.0;
  bool quiet = false;
  app.add_option("--bind", bind, "local address of the FC side");
  app.add_option("--port", port, "UDP port the server sends to")->check(CLI::Range(1, 65535));
  app.add_option("--server", server, "accept datagrams from this address only (default: any)");
  app.add_option("--uart", uart, "QEMU's serial chardev, a Unix socket (-chardev socket,path=...,server=on)")->required();
  app.add_option("--connect-timeout-ms", connect_timeout_ms, "how long to retry connecting to the UART socket");
  app.add_option("--record", record, "write every datagram (D) and reply (U) as hex lines");
  app.add_option("--stats-json", stats_json, "write the counters at the end");
  app.add_option("--duration", duration_s, "stop after this many seconds (0: at SIGINT / SIGTERM)");
  app.add_flag("--quiet", quiet, "no start-up line");
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  link::UdpConfig uc;
  uc.bind_address = bind;
  uc.bind_port = static_cast<std::uint16_t>(port);
  uc.peer_address = server;
  uc.peer_port = 0;
  std::string err;
  auto udp = link::UdpTransport::Open(uc, &err);
  if (!udp) {
    std::fprintf(stderr, "xvert_pil_bridge: %s\n", err.c_str());
    return 2;
  }
  const int ufd = ConnectUart(uart, connect_timeout_ms, &err);
  if (ufd < 0) {
    std::fprintf(stderr, "xvert_pil_bridge: UART: %s\n", err.c_str());
    return 2;
  }
  std::FILE* rec = nullptr;
  if (!record.empty()) {
    rec = std::fopen(record.c_str(), "w");
    if (rec == nullptr) {
      std::fprintf(stderr, "xvert_pil_bridge: --record '%s': cannot open for writing\n", record.c_str());
      return 2;
    }
  }
  if (!quiet) {
    std::printf("xvert_pil_bridge: UDP %s:%u (accepting %s) <-> UART %s (COBS frames)\n", bind.c_str(),
                static_cast<unsigned>(udp->local_port()), server.empty() ? "any source" : server.c_str(), uart.c_str());
    std::fflush(stdout);
  }

  Stats s;
  std::uint8_t buf[kRxCapacity];
  std::uint8_t frame[kFrameCapacity + 1];
  std::uint8_t reply[kRxCapacity];
  std::uint8_t chunk[512];
  link::CobsFrameCollector<kFrameCapacity> collector;
  link::UdpTransport::Datagram dg;
  std::int64_t pending_rx_ns = -1;  // receive time of the datagram awaiting its reply
  bool uart_closed = false;
  const std::int64_t t0 = rt::MonotonicNs();
  const std::int64_t end = duration_s > 0.0 ? t0 + static_cast<std::int64_t>(duration_s * 1e9) : INT64_MAX;
  while (g_stop == 0 && !uart_closed && rt::MonotonicNs() < end) {
    pollfd fds[2] = {{udp->fd(), POLLIN, 0}, {ufd, POLLIN, 0}};
    const int r = ::poll(fds, 2, 50);
    if (r < 0 && errno != EINTR) break;
    if (r <= 0) continue;
    if (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) {
      const ssize_t n = ::recv(ufd, chunk, sizeof chunk, 0);
      if (n <= 0) {
        if (n == 0 || (errno != EINTR && errno != EAGAIN)) uart_closed = true;
      } else {
        for (ssize_t i = 0; i < n; ++i) {
          if (!collector.Push(chunk[i])) continue;
          const long m = link::CobsDecode(collector.frame(), collector.size(), reply, sizeof reply);
          if (m < 0) {
            ++s.bad_frames;
            continue;
          }
          ++s.frames_back;
          RecordLine(rec, 'U', reply, static_cast<std::size_t>(m));
          if (udp->Send(reply, static_cast<std::size_t>(m))) {
            ++s.replies;
            if (pending_rx_ns >= 0) s.bridge_rtt_ns.Record(rt::MonotonicNs() - pending_rx_ns);
            pending_rx_ns = -1;
          } else {
            ++s.send_failed;
          }
        }
      }
    }
    if (fds[0].revents & POLLIN) {
      while (udp->Receive(buf, sizeof buf, &dg)) {
        // The whole datagram as one frame (a truncated one as far as it was
        // read: the image refuses it, as the board refuses a short one).
        const std::size_t f = link::CobsEncode(buf, dg.len, frame, sizeof frame - 1);
        frame[f] = link::kCobsDelimiter;
        if (pending_rx_ns >= 0) ++s.unanswered;
        pending_rx_ns = dg.rx_mono_ns;
        ++s.datagrams;
        RecordLine(rec, 'D', buf, dg.len);
        if (!WriteAll(ufd, frame, f + 1)) {
          uart_closed = true;
          break;
        }
      }
    }
  }
  const double elapsed_s = static_cast<double>(rt::MonotonicNs() - t0) * 1e-9;
  ::close(ufd);
  if (rec != nullptr) std::fclose(rec);

  const rt::LatencySummary p = s.bridge_rtt_ns.Summary();
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const auto l = [](std::int64_t v) { return static_cast<long long>(v); };
  std::printf("xvert_pil_bridge: %llu datagrams to the image, %llu frames back (%llu did not unstuff), %llu replies, "
              "%llu send failed, %llu unanswered before the next; bridge round trip p50 %.1f us p99 %.1f us max %.1f us, "
              "%.1f s%s\n",
              u(s.datagrams), u(s.frames_back), u(s.bad_frames), u(s.replies), u(s.send_failed), u(s.unanswered),
              static_cast<double>(p.p50_ns) / 1e3, static_cast<double>(p.p99_ns) / 1e3,
              static_cast<double>(p.max_ns) / 1e3, elapsed_s, uart_closed ? " (the UART socket closed)" : "");
  if (!stats_json.empty()) {
    std::FILE* f = std::fopen(stats_json.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "xvert_pil_bridge: --stats-json '%s': cannot write\n", stats_json.c_str());
      return 1;
    }
    std::fprintf(f,
                 "{\n  \"elapsed_s\": %.3f,\n  \"uart_closed\": %s,\n  \"datagrams\": %llu,\n  \"frames_back\": %llu,\n"
                 "  \"bad_frames\": %llu,\n  \"replies\": %llu,\n  \"send_failed\": %llu,\n  \"unanswered\": %llu,\n"
                 "  \"bridge_rtt_ns\": {\"count\": %llu, \"min\": %lld, \"p50\": %lld, \"p90\": %lld, \"p99\": %lld, "
                 "\"p999\": %lld, \"max\": %lld}\n}\n",
                 elapsed_s, uart_closed ? "true" : "false", u(s.datagrams), u(s.frames_back), u(s.bad_frames),
                 u(s.replies), u(s.send_failed), u(s.unanswered), u(p.count), l(p.min_ns), l(p.p50_ns), l(p.p90_ns),
                 l(p.p99_ns), l(p.p999_ns), l(p.max_ns));
    std::fclose(f);
  }
  return uart_closed ? 1 : 0;
}
