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
#include <memory>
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

struct BridgeOptions {
  std::string bind = "127.0.0.1", server, uart, record, stats_json;
  int port = link::kDefaultFcPort;
  int connect_timeout_ms = 5000;
  double duration_s = 0.0;
  bool quiet = false;
};

void DeclareOptions(CLI::App& app, BridgeOptions* o) {
  app.add_option("--bind", o->bind, "local address of the FC side");
  app.add_option("--port", o->port, "UDP port the server sends to")->check(CLI::Range(1, 65535));
  app.add_option("--server", o->server, "accept datagrams from this address only (default: any)");
  app.add_option("--uart", o->uart, "QEMU's serial chardev, a Unix socket (-chardev socket,path=...,server=on)")
      ->required();
  app.add_option("--connect-timeout-ms", o->connect_timeout_ms, "how long to retry connecting to the UART socket");
  app.add_option("--record", o->record, "write every datagram (D) and reply (U) as hex lines");
  app.add_option("--stats-json", o->stats_json, "write the counters at the end");
  app.add_option("--duration", o->duration_s, "stop after this many seconds (0: at SIGINT / SIGTERM)");
  app.add_flag("--quiet", o->quiet, "no start-up line");
}

// The bridge between the two sockets: Open() the UDP socket, the UART and
// the record (2 when one cannot be opened, the reason printed), Run() until
// --duration, SIGINT, SIGTERM or the UART socket closing, then Report():
// the summary line and the stats JSON, and the exit status (1 when the UART
// closed or the stats JSON cannot be written). A datagram is forwarded as
// one COBS frame; each frame back that unstuffs is one reply to the
// server, and times the bridge's round trip of the datagram awaiting it.
class PilBridge {
 public:
  explicit PilBridge(const BridgeOptions& o) : o_(o) {}
  ~PilBridge() {
    if (ufd_ >= 0) ::close(ufd_);
    if (rec_ != nullptr) std::fclose(rec_);
  }

  int Open() {
    link::UdpConfig uc;
    uc.bind_address = o_.bind;
    uc.bind_port = static_cast<std::uint16_t>(o_.port);
    uc.peer_address = o_.server;
    uc.peer_port = 0;
    std::string err;
    udp_ = link::UdpTransport::Open(uc, &err);
    if (!udp_) {
      std::fprintf(stderr, "xvert_pil_bridge: %s\n", err.c_str());
      return 2;
    }
    ufd_ = ConnectUart(o_.uart, o_.connect_timeout_ms, &err);
    if (ufd_ < 0) {
      std::fprintf(stderr, "xvert_pil_bridge: UART: %s\n", err.c_str());
      return 2;
    }
    if (!o_.record.empty()) {
      rec_ = std::fopen(o_.record.c_str(), "w");
      if (rec_ == nullptr) {
        std::fprintf(stderr, "xvert_pil_bridge: --record '%s': cannot open for writing\n", o_.record.c_str());
        return 2;
      }
    }
    if (!o_.quiet) {
      std::printf("xvert_pil_bridge: UDP %s:%u (accepting %s) <-> UART %s (COBS frames)\n", o_.bind.c_str(),
                  static_cast<unsigned>(udp_->local_port()), o_.server.empty() ? "any source" : o_.server.c_str(),
                  o_.uart.c_str());
      std::fflush(stdout);
    }
    return 0;
  }

  void Run() {
    const std::int64_t t0 = rt::MonotonicNs();
    const std::int64_t end = o_.duration_s > 0.0 ? t0 + static_cast<std::int64_t>(o_.duration_s * 1e9) : INT64_MAX;
    while (g_stop == 0 && !uart_closed_ && rt::MonotonicNs() < end) {
      pollfd fds[2] = {{udp_->fd(), POLLIN, 0}, {ufd_, POLLIN, 0}};
      const int r = ::poll(fds, 2, 50);
      if (r < 0 && errno != EINTR) break;
      if (r <= 0) continue;
      if (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) FromUart();
      if (fds[0].revents & POLLIN) ToUart();
    }
    elapsed_s_ = static_cast<double>(rt::MonotonicNs() - t0) * 1e-9;
    ::close(ufd_);
    ufd_ = -1;
    if (rec_ != nullptr) std::fclose(rec_);
    rec_ = nullptr;
  }

  int Report() const {
    const rt::LatencySummary p = s_.bridge_rtt_ns.Summary();
    const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    const auto l = [](std::int64_t v) { return static_cast<long long>(v); };
    std::printf("xvert_pil_bridge: %llu datagrams to the image, %llu frames back (%llu did not unstuff), %llu replies, "
                "%llu send failed, %llu unanswered before the next; bridge round trip p50 %.1f us p99 %.1f us max %.1f "
                "us, %.1f s%s\n",
                u(s_.datagrams), u(s_.frames_back), u(s_.bad_frames), u(s_.replies), u(s_.send_failed),
                u(s_.unanswered), static_cast<double>(p.p50_ns) / 1e3, static_cast<double>(p.p99_ns) / 1e3,
                static_cast<double>(p.max_ns) / 1e3, elapsed_s_, uart_closed_ ? " (the UART socket closed)" : "");
    if (!o_.stats_json.empty()) {
      std::FILE* f = std::fopen(o_.stats_json.c_str(), "w");
      if (f == nullptr) {
        std::fprintf(stderr, "xvert_pil_bridge: --stats-json '%s': cannot write\n", o_.stats_json.c_str());
        return 1;
      }
      std::fprintf(f,
                   "{\n  \"elapsed_s\": %.3f,\n  \"uart_closed\": %s,\n  \"datagrams\": %llu,\n  \"frames_back\": "
                   "%llu,\n  \"bad_frames\": %llu,\n  \"replies\": %llu,\n  \"send_failed\": %llu,\n  "
                   "\"unanswered\": %llu,\n  \"bridge_rtt_ns\": {\"count\": %llu, \"min\": %lld, \"p50\": %lld, "
                   "\"p90\": %lld, \"p99\": %lld, \"p999\": %lld, \"max\": %lld}\n}\n",
                   elapsed_s_, uart_closed_ ? "true" : "false", u(s_.datagrams), u(s_.frames_back), u(s_.bad_frames),
                   u(s_.replies), u(s_.send_failed), u(s_.unanswered), u(p.count), l(p.min_ns), l(p.p50_ns),
                   l(p.p90_ns), l(p.p99_ns), l(p.p999_ns), l(p.max_ns));
      std::fclose(f);
    }
    return uart_closed_ ? 1 : 0;
  }

 private:
  // What the UART has: each complete frame that unstuffs goes to the server.
  void FromUart() {
    const ssize_t n = ::recv(ufd_, chunk_, sizeof chunk_, 0);
    if (n <= 0) {
      if (n == 0 || (errno != EINTR && errno != EAGAIN)) uart_closed_ = true;
      return;
    }
    for (ssize_t i = 0; i < n; ++i) {
      if (!collector_.Push(chunk_[i])) continue;
      const long m = link::CobsDecode(collector_.frame(), collector_.size(), reply_, sizeof reply_);
      if (m < 0) {
        ++s_.bad_frames;
        continue;
      }
      ++s_.frames_back;
      RecordLine(rec_, 'U', reply_, static_cast<std::size_t>(m));
      if (udp_->Send(reply_, static_cast<std::size_t>(m))) {
        ++s_.replies;
        if (pending_rx_ns_ >= 0) s_.bridge_rtt_ns.Record(rt::MonotonicNs() - pending_rx_ns_);
        pending_rx_ns_ = -1;
      } else {
        ++s_.send_failed;
      }
    }
  }

  // Every datagram waiting, each as one frame to the UART.
  void ToUart() {
    while (udp_->Receive(buf_, sizeof buf_, &dg_)) {
      // The whole datagram as one frame (a truncated one as far as it was
      // read: the image refuses it, as the board refuses a short one).
      const std::size_t f = link::CobsEncode(buf_, dg_.len, frame_, sizeof frame_ - 1);
      frame_[f] = link::kCobsDelimiter;
      if (pending_rx_ns_ >= 0) ++s_.unanswered;
      pending_rx_ns_ = dg_.rx_mono_ns;
      ++s_.datagrams;
      RecordLine(rec_, 'D', buf_, dg_.len);
      if (!WriteAll(ufd_, frame_, f + 1)) {
        uart_closed_ = true;
        break;
      }
    }
  }

  const BridgeOptions& o_;
  std::unique_ptr<link::UdpTransport> udp_;
  int ufd_ = -1;
  std::FILE* rec_ = nullptr;
  Stats s_;
  std::uint8_t buf_[kRxCapacity];
  std::uint8_t frame_[kFrameCapacity + 1];
  std::uint8_t reply_[kRxCapacity];
  std::uint8_t chunk_[512];
  link::CobsFrameCollector<kFrameCapacity> collector_;
  link::UdpTransport::Datagram dg_;
  std::int64_t pending_rx_ns_ = -1;  // receive time of the datagram awaiting its reply
  bool uart_closed_ = false;
  double elapsed_s_ = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"xvert_pil_bridge: the rig's FC-link UDP <-> COBS frames on the emulated nRF51's UART (QEMU microbit)"};
  BridgeOptions o;
  DeclareOptions(app, &o);
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  PilBridge bridge(o);
  if (const int rc = bridge.Open(); rc != 0) return rc;
  bridge.Run();
  return bridge.Report();
}
