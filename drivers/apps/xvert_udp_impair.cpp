// xvert_udp_impair: a UDP relay that impairs the FC link in user space (this
// kernel has no netem), so that the HIL server and the FC (or fc_emulator)
// are impaired without either knowing.
//
//   xvert_udp_impair --listen-port A --forward-to 127.0.0.1:B
//       [--listen-address 127.0.0.1] [--accept-from ADDR]
//       [--down-delay-ms D] [--down-jitter-ms J] [--down-jitter none|uniform|normal]
//       [--down-loss P] [--down-dup P] [--down-reorder P] [--down-seed S]
//       [--up-...  the same for the uplink]
//       [--duration-s T] [--json-out FILE] [--cpu C] [--fifo PRIO] [--dma-latency US]
//
// Downlink: datagrams arriving on A (from --accept-from, default any source
// on A's address family) go through the downlink Impairment and are sent on
// to B from a second socket bound to an ephemeral port. Uplink: datagrams
// arriving on that second socket from exactly B go through the uplink
// Impairment and are sent back, from A, to the last source seen on A. Point
// the HIL server at A instead of the FC, and the FC sees the relay's second
// socket as its server.
//
// Timing: a packet is offered to its Impairment at its kernel receive stamp
// (CLOCK_MONOTONIC, see udp_transport.hpp), so the configured delay runs from
// its arrival at the relay, not from when the relay woke up. The relay sleeps
// in ppoll until the next release (timer slack 1 ns); how late it actually
// sent each packet after its scheduled release time is recorded per
// direction (release_lateness: p50/p99/max) and is the relay's own added
// latency on top of the configured impairment, together with one
// receive-to-send hop. Measure it for the rig with xvert_udp_pingpong
// through the relay at zero impairment.
//
// Datagrams larger than Impairment::kMaxPacketBytes (512) cannot be relayed:
// they are counted (oversized), never forwarded.
//
// Prints its counters on exit (SIGINT/SIGTERM, or after --duration-s) and,
// with --json-out, writes them as one JSON object. Exit status 0; 2 on a bad
// option or set-up error.
#include <arpa/inet.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include "stop_signal_fd.hpp"
#include "xvert/link/impairment.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert/rt/stop_signal.hpp"

namespace {

using xvert::link::Impairment;
using xvert::link::ImpairmentConfig;
using xvert::link::UdpConfig;
using xvert::link::UdpTransport;

struct DirectionOptions {
  ImpairmentConfig config;
  std::string jitter_kind = "none";
};

struct Options {
  std::string listen_address = "127.0.0.1";
  std::uint16_t listen_port = 0;
  std::string forward_to;
  std::string accept_from;
  DirectionOptions down, up;
  double duration_s = 0;
  std::string json_out;
  int cpu = -1;
  int fifo = 0;
  int dma_latency_us = -1;
};


void AddDirectionOptions(CLI::App& app, const std::string& prefix, DirectionOptions* d) {
  app.add_option("--" + prefix + "-delay-ms", d->config.delay_ms, prefix + "link constant delay (ms)");
  app.add_option("--" + prefix + "-jitter-ms", d->config.jitter_ms, prefix + "link jitter scale (ms)");
  app.add_option("--" + prefix + "-jitter", d->jitter_kind, prefix + "link jitter: none, uniform or normal");
  app.add_option("--" + prefix + "-loss", d->config.loss, prefix + "link loss probability");
  app.add_option("--" + prefix + "-dup", d->config.duplicate, prefix + "link duplication probability");
  app.add_option("--" + prefix + "-reorder", d->config.reorder, prefix + "link reorder probability");
  app.add_option("--" + prefix + "-seed", d->config.seed, prefix + "link PRNG seed");
}

// One direction: receive on `from`, impair, send with `to`.
struct Direction {
  const char* name;
  UdpTransport* from;
  UdpTransport* to;
  std::unique_ptr<Impairment> impairment;
  xvert::rt::LatencyHistogram lateness;
  std::uint64_t truncated_rx = 0;  // too large for the receive buffer (never relayed)

  void Pump(std::uint8_t* buf, std::size_t cap) {
    UdpTransport::Datagram d;
    while (from->Receive(buf, cap, &d)) {
      if (d.truncated) {
        ++truncated_rx;
        continue;
      }
      impairment->Offer(buf, d.len, d.rx_mono_ns);
    }
  }

  void Flush(std::uint8_t* buf, std::size_t cap) {
    std::size_t len = 0;
    std::int64_t due = 0;
    while (impairment->Release(xvert::rt::MonotonicNs(), buf, cap, &len, &due)) {
      to->Send(buf, len);
      lateness.Record(xvert::rt::MonotonicNs() - due);
    }
  }
};

std::string DirectionJson(const Direction& d) {
  const auto rx = d.from->counters();
  const auto tx = d.to->counters();
  const auto k = d.impairment->counters();
  const auto& c = d.impairment->config();
  const auto late = d.lateness.Summary();
  char buf[1600];
  std::snprintf(
      buf, sizeof buf,
      "{\"config\": {\"seed\": %" PRIu64
      ", \"delay_ms\": %g, \"jitter_ms\": %g, \"jitter\": \"%s\", \"loss\": %g, \"duplicate\": %g, "
      "\"reorder\": %g}, "
      "\"rx\": {\"received\": %" PRIu64 ", \"rejected_source\": %" PRIu64 ", \"truncated\": %" PRIu64
      ", \"kernel_dropped\": %" PRIu64 ", \"receive_errors\": %" PRIu64 "}, "
      "\"impairment\": {\"offered\": %" PRIu64 ", \"dropped\": %" PRIu64 ", \"duplicated\": %" PRIu64
      ", \"reordered\": %" PRIu64 ", \"delayed\": %" PRIu64 ", \"released\": %" PRIu64 ", \"overflow\": %" PRIu64
      ", \"oversized\": %" PRIu64 ", \"queued\": %zu}, "
      "\"tx\": {\"sent\": %" PRIu64 ", \"send_failed\": %" PRIu64 "}, "
      "\"release_lateness_us\": {\"count\": %" PRIu64 ", \"p50\": %.3f, \"p99\": %.3f, \"max\": %.3f}}",
      c.seed, c.delay_ms, c.jitter_ms, xvert::link::ToString(c.jitter_kind), c.loss, c.duplicate, c.reorder,
      rx.received, rx.rejected_source, d.truncated_rx, rx.kernel_dropped, rx.receive_errors, k.offered, k.dropped,
      k.duplicated, k.reordered, k.delayed, k.released, k.overflow, k.oversized, d.impairment->queued(), tx.sent,
      tx.send_failed, late.count, static_cast<double>(late.p50_ns) / 1e3, static_cast<double>(late.p99_ns) / 1e3,
      static_cast<double>(late.max_ns) / 1e3);
  return buf;
}

void PrintDirection(const Direction& d) {
  const auto rx = d.from->counters();
  const auto tx = d.to->counters();
  const auto k = d.impairment->counters();
  const auto late = d.lateness.Summary();
  std::printf("%s: rx %" PRIu64 " (rejected_source %" PRIu64 ", truncated %" PRIu64 ", kernel_dropped %" PRIu64
              ") | offered %" PRIu64 " dropped %" PRIu64 " duplicated %" PRIu64 " reordered %" PRIu64
              " delayed %" PRIu64 " released %" PRIu64 " overflow %" PRIu64 " oversized %" PRIu64 " queued %zu"
              " | tx sent %" PRIu64 " send_failed %" PRIu64 " | release lateness p50 %.1f p99 %.1f max %.1f us\n",
              d.name, rx.received, rx.rejected_source, d.truncated_rx, rx.kernel_dropped, k.offered, k.dropped,
              k.duplicated, k.reordered, k.delayed, k.released, k.overflow, k.oversized, d.impairment->queued(),
              tx.sent, tx.send_failed, static_cast<double>(late.p50_ns) / 1e3, static_cast<double>(late.p99_ns) / 1e3,
              static_cast<double>(late.max_ns) / 1e3);
}

std::string ApplyPlacement(int cpu, int fifo) {
  std::string placement;
  if (fifo > 0) {
    xvert::rt::RealtimeRequest request;
    request.priority = fifo;
    request.cpu = cpu;
    const xvert::rt::RealtimeGrant grant = xvert::rt::EnterRealtime(request);
    placement = grant.fifo ? "SCHED_FIFO " + std::to_string(grant.priority) : "SCHED_OTHER";
    placement += grant.pinned ? ", cpu " + std::to_string(grant.cpu) : ", unpinned";
    if (!grant.note.empty()) placement += " (" + grant.note + ")";
    return placement;
  }
  // Minimum timer slack so that the ppoll wake-ups keep the release times.
  (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  placement = "SCHED_OTHER";
  if (cpu >= 0) {
    placement += xvert::rt::PinCurrentThread(cpu) ? ", cpu " + std::to_string(cpu)
                                                  : ", unpinned (cpu " + std::to_string(cpu) + " refused)";
  } else {
    placement += ", unpinned";
  }
  return placement;
}

int Fail(const std::string& message) {
  std::fprintf(stderr, "xvert_udp_impair: %s\n", message.c_str());
  return 2;
}

void DeclareOptions(CLI::App& app, Options* o) {
  app.add_option("--listen-address", o->listen_address, "address of the listening socket A (default 127.0.0.1)");
  app.add_option("--listen-port", o->listen_port, "port A, where the HIL server sends (0: pick one)")->required();
  app.add_option("--forward-to", o->forward_to, "ADDR:PORT B, the FC (or emulator)")->required();
  app.add_option("--accept-from", o->accept_from, "only source address accepted on A (default: any)");
  AddDirectionOptions(app, "down", &o->down);
  AddDirectionOptions(app, "up", &o->up);
  app.add_option("--duration-s", o->duration_s, "exit after this many seconds (0: until SIGINT/SIGTERM)");
  app.add_option("--json-out", o->json_out, "write the final counters as JSON to FILE");
  app.add_option("--cpu", o->cpu, "pin the relay thread to this CPU");
  app.add_option("--fifo", o->fifo, "SCHED_FIFO priority (1..99); 0: SCHED_OTHER")->check(CLI::Range(0, 99));
  app.add_option("--dma-latency", o->dma_latency_us, "hold a /dev/cpu_dma_latency request (us) while relaying");
}

// Each direction's jitter kind parsed and its Impairment checked: 0, or
// Fail's 2.
int CheckOptions(Options* o) {
  for (DirectionOptions* d : {&o->down, &o->up}) {
    if (!xvert::link::ParseJitter(d->jitter_kind, &d->config.jitter_kind)) {
      return Fail("jitter kind '" + d->jitter_kind + "' is not none, uniform or normal");
    }
    std::string error;
    if (!d->config.Validate(&error)) return Fail((d == &o->down ? "downlink " : "uplink ") + error);
    if (d->config.jitter_ms > 0 && d->config.jitter_kind == ImpairmentConfig::Jitter::kNone) {
      return Fail(std::string(d == &o->down ? "--down" : "--up") + "-jitter-ms given with jitter kind none");
    }
  }
  if (!(o->duration_s >= 0)) return Fail("--duration-s must be >= 0");
  return 0;
}

// A (listening) and the socket that forwards to B.
struct Sockets {
  std::unique_ptr<UdpTransport> listen, forward;
};

int OpenSockets(const Options& o, Sockets* s) {
  UdpConfig listen_config;
  listen_config.bind_address = o.listen_address;
  listen_config.bind_port = o.listen_port;
  listen_config.peer_address = o.accept_from;  // empty: any source; replies go to the last one
  UdpConfig forward_config;
  if (!xvert::link::ParseEndpoint(o.forward_to, &forward_config.peer_address, &forward_config.peer_port)) {
    return Fail("--forward-to '" + o.forward_to + "' is not IPv4 address:port");
  }
  forward_config.bind_address = o.listen_address;
  std::string error;
  s->listen = UdpTransport::Open(listen_config, &error);
  if (!s->listen) return Fail("listening socket: " + error);
  s->forward = UdpTransport::Open(forward_config, &error);
  if (!s->forward) return Fail("forwarding socket: " + error);
  return 0;
}

// The relay until end_ns or a stop signal on sfd: what is due released,
// then a sleep in ppoll until the next release, a datagram or the signal.
// 0, or Fail's 2 when ppoll fails.
int Relay(Direction& down, Direction& up, int sfd, std::int64_t end_ns) {
  constexpr std::size_t kBufBytes = 2048;  // > kMaxPacketBytes: larger datagrams are seen whole and counted
  std::uint8_t buf[kBufBytes];
  for (;;) {
    down.Flush(buf, kBufBytes);
    up.Flush(buf, kBufBytes);
    const std::int64_t now = xvert::rt::MonotonicNs();
    if (now >= end_ns) break;
    const std::int64_t next =
        std::min({down.impairment->NextReleaseNs(), up.impairment->NextReleaseNs(), end_ns});
    timespec ts{};
    const timespec* tsp = nullptr;
    if (next != std::numeric_limits<std::int64_t>::max()) {
      ts = xvert::rt::NsToTimespec(std::max<std::int64_t>(0, next - now));
      tsp = &ts;
    }
    pollfd fds[3] = {{down.from->fd(), POLLIN, 0}, {up.from->fd(), POLLIN, 0}, {sfd, POLLIN, 0}};
    if (ppoll(fds, 3, tsp, nullptr) < 0 && errno != EINTR) return Fail(std::string("ppoll: ") + std::strerror(errno));
    if (fds[2].revents != 0) break;
    if (fds[0].revents != 0) down.Pump(buf, kBufBytes);
    if (fds[1].revents != 0) up.Pump(buf, kBufBytes);
  }
  return 0;
}

// The counters on stdout and, with --json-out, as JSON: 0, or Fail's 2.
int Report(const Options& o, const Sockets& s, const Direction& down, const Direction& up,
           const std::string& placement) {
  PrintDirection(down);
  PrintDirection(up);
  if (!s.listen->last_reject().empty()) std::printf("%s\n", s.listen->last_reject().c_str());
  if (!s.forward->last_reject().empty()) std::printf("%s\n", s.forward->last_reject().c_str());
  if (!o.json_out.empty()) {
    std::ofstream f(o.json_out);
    f << "{\"tool\": \"xvert_udp_impair\", \"listen_port\": " << s.listen->local_port() << ", \"forward_to\": \""
      << o.forward_to << "\", \"forward_port\": " << s.forward->local_port() << ", \"placement\": \"" << placement
      << "\", \"downlink\": " << DirectionJson(down) << ", \"uplink\": " << DirectionJson(up) << "}\n";
    if (!f) return Fail("cannot write --json-out " + o.json_out);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"UDP relay with user-space link impairment in each direction"};
  DeclareOptions(app, &o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (const int rc = CheckOptions(&o); rc != 0) return rc;
  Sockets sockets;
  if (const int rc = OpenSockets(o, &sockets); rc != 0) return rc;
  const int sfd = xvert::udp_tools::StopSignalFd();  // SIGINT/SIGTERM
  if (sfd < 0) return Fail(std::string("signalfd: ") + std::strerror(errno));

  Direction down{"downlink", sockets.listen.get(), sockets.forward.get(), std::make_unique<Impairment>(o.down.config),
                 {}, 0};
  Direction up{"uplink", sockets.forward.get(), sockets.listen.get(), std::make_unique<Impairment>(o.up.config), {}, 0};
  xvert::rt::CpuLatencyRequest dma(o.dma_latency_us);
  if (!dma.note().empty()) std::fprintf(stderr, "xvert_udp_impair: %s\n", dma.note().c_str());
  std::string placement = ApplyPlacement(o.cpu, o.fifo);
  if (dma.active()) placement += ", cpu_dma_latency " + std::to_string(dma.latency_us()) + " us";
  std::printf("xvert_udp_impair: listening %s:%u -> %s (forwarding from %s:%u); %s\n", o.listen_address.c_str(),
              sockets.listen->local_port(), o.forward_to.c_str(), o.listen_address.c_str(),
              sockets.forward->local_port(), placement.c_str());
  std::fflush(stdout);

  const std::int64_t end_ns = o.duration_s > 0
                                  ? xvert::rt::MonotonicNs() + static_cast<std::int64_t>(o.duration_s * 1e9)
                                  : std::numeric_limits<std::int64_t>::max();
  if (const int rc = Relay(down, up, sfd, end_ns); rc != 0) return rc;
  return Report(o, sockets, down, up, placement);
}
