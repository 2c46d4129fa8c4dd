// xvert_udp_pingpong: the bare UDP round-trip baseline that the HIL server's
// added latency is compared against (ARCHITECTURE.md, "What this machine
// allows").
//
//   xvert_udp_pingpong --server --port P [--bind ADDR] [--cpu C] [--fifo PRIO]
//       echoes every datagram back to its sender at once, same size, until
//       SIGINT/SIGTERM (or --count N datagrams echoed).
//   xvert_udp_pingpong --client --to 127.0.0.1:P [--rate 200] [--size 96]
//       [--count N] [--warmup W] [--cpu C] [--fifo PRIO] [--dma-latency US]
//       [--json FILE|-] [--samples-out FILE.csv]
//       sends N datagrams at the rate (absolute CLOCK_MONOTONIC deadlines),
//       each carrying its sequence number and send time, and measures per
//       exchange, in microseconds:
//         rtt_user:   CLOCK_MONOTONIC after Receive returned - before sendto
//         rtt_kernel: the reply's kernel receive stamp (SO_TIMESTAMPNS,
//                     converted to CLOCK_MONOTONIC) - before sendto, i.e.
//                     without the client's own wake-up
//       and prints count, p50/p90/p99/p99.9/max of both, with the thread
//       placement (CPU, policy, priority) in force, since placement moves the
//       result as much as priority does. Exact percentiles (nearest rank over
//       every sample; the samples are preallocated).
//   xvert_udp_pingpong --client --fc-protocol --to FC_ADDRESS:PORT ...
//       the same against a flight controller (xvert_fc_emulator, the board)
//       instead of an echo: each datagram is a valid 96-byte downlink
//       (drivers/PROTOCOL.md; a hover frame, seq = the exchange's index,
//       send_time_ns = the send time) and each reply must decode as its
//       uplink (echo_seq identifies it). Also records the FC's own
//       fc_proc_ns per reply, so that the round trip is measured exactly as
//       the HIL server measures its own (send -> the reply's kernel stamp),
//       against the same FC: the baseline of scripts/hil_latency_bench.sh.
//
// A reply not back by the next send deadline counts as lost; one arriving
// after that counts as late (and is not a sample). --warmup exchanges (20 by
// default) run first and are not recorded. --samples-out writes one CSV row
// per recorded exchange (seq, send time since start, both RTTs in ns, and
// with --fc-protocol the FC's fc_proc_ns; -1 for a lost reply or none) to
// find out when the outliers happened.
//
// Exit status: 0; 1 if any reply was lost; 2 on a bad option or set-up error.
#include <arpa/inet.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <poll.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stop_signal_fd.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert/rt/stop_signal.hpp"

namespace {

using xvert::link::UdpConfig;
using xvert::link::UdpTransport;

constexpr std::size_t kHeaderBytes = 16;  // u64 seq, i64 send_ns
constexpr std::size_t kMaxDatagram = 65507;

struct Options {
  bool server = false;
  bool client = false;
  std::uint16_t port = 0;
  std::string bind = "127.0.0.1";
  std::string to;
  double rate_hz = 200;
  std::size_t size = 96;
  std::uint64_t count = 1000;
  std::uint64_t warmup = 20;
  int cpu = -1;
  int fifo = 0;
  int dma_latency_us = -1;
  std::string json;
  std::string samples_out;
  bool fc_protocol = false;
};

struct Sample {
  std::uint64_t seq;
  std::int64_t send_offset_ns;  // since the first deadline
  std::int64_t rtt_user_ns;     // -1: lost
  std::int64_t rtt_kernel_ns;   // -1: lost or no kernel stamp
  std::int64_t fc_proc_ns;      // --fc-protocol: the reply's fc_proc_ns; -1 otherwise
};

// "a.b.c.d:port".

// Thread placement for the calling thread: SCHED_FIFO (with mlockall and
// pinning) through xvert::rt when fifo > 0, else only pinning if asked.
std::string ApplyPlacement(int cpu, int fifo) {
  std::string placement;
  if (fifo > 0) {
    xvert::rt::RealtimeRequest request;
    request.priority = fifo;
    request.cpu = cpu;
    const xvert::rt::RealtimeGrant grant = xvert::rt::EnterRealtime(request);
    placement = grant.fifo ? "SCHED_FIFO " + std::to_string(grant.priority) : "SCHED_OTHER";
    placement += grant.pinned ? ", cpu " + std::to_string(grant.cpu) : ", unpinned";
    placement += grant.memory_locked ? ", mlockall" : "";
    if (!grant.note.empty()) placement += " (" + grant.note + ")";
    return placement;
  }
  placement = "SCHED_OTHER";
  if (cpu >= 0) {
    placement += xvert::rt::PinCurrentThread(cpu) ? ", cpu " + std::to_string(cpu)
                                                  : ", unpinned (cpu " + std::to_string(cpu) + " refused)";
  } else {
    placement += ", unpinned";
  }
  return placement;
}

int RunServer(const Options& o) {
  UdpConfig config;
  config.bind_address = o.bind;
  config.bind_port = o.port;
  // peer_address empty: an echo server answers anyone on its (loopback) address.
  std::string error;
  auto udp = UdpTransport::Open(config, &error);
  if (!udp) {
    std::fprintf(stderr, "xvert_udp_pingpong: %s\n", error.c_str());
    return 2;
  }
  const int sfd = xvert::udp_tools::StopSignalFd();
  const std::string placement = ApplyPlacement(o.cpu, o.fifo);
  std::printf("xvert_udp_pingpong server: %s:%u, %s\n", o.bind.c_str(), udp->local_port(), placement.c_str());
  std::fflush(stdout);
  std::vector<std::uint8_t> buf(kMaxDatagram);
  std::uint64_t echoed = 0;
  const std::uint64_t limit = o.count;  // 0: until a signal
  pollfd fds[2] = {{udp->fd(), POLLIN, 0}, {sfd, POLLIN, 0}};
  bool stop = false;
  while (!stop) {
    if (poll(fds, 2, -1) < 0 && errno != EINTR) break;
    if (fds[1].revents != 0) break;
    UdpTransport::Datagram d;
    while (udp->Receive(buf.data(), buf.size(), &d)) {
      udp->SendTo(d.source, buf.data(), d.len);
      if (limit != 0 && ++echoed >= limit) {
        stop = true;
        break;
      }
    }
  }
  const auto c = udp->counters();
  std::printf("xvert_udp_pingpong server: received %" PRIu64 " sent %" PRIu64 " send_failed %" PRIu64
              " truncated %" PRIu64 " kernel_dropped %" PRIu64 "\n",
              c.received, c.sent, c.send_failed, c.truncated, c.kernel_dropped);
  return 0;
}

struct Percentiles {
  std::uint64_t count = 0;
  double p50_us = 0, p90_us = 0, p99_us = 0, p999_us = 0, max_us = 0, min_us = 0, mean_us = 0;
};

// Nearest rank over sorted samples.
Percentiles Summarise(std::vector<std::int64_t>* samples) {
  Percentiles p;
  p.count = samples->size();
  if (samples->empty()) return p;
  std::sort(samples->begin(), samples->end());
  auto at = [&](double q) {
    const auto n = static_cast<double>(samples->size());
    auto rank = static_cast<std::size_t>(std::ceil(q / 100.0 * n));
    rank = std::clamp<std::size_t>(rank, 1, samples->size());
    return static_cast<double>((*samples)[rank - 1]) / 1e3;
  };
  p.p50_us = at(50);
  p.p90_us = at(90);
  p.p99_us = at(99);
  p.p999_us = at(99.9);
  p.max_us = static_cast<double>(samples->back()) / 1e3;
  p.min_us = static_cast<double>(samples->front()) / 1e3;
  double sum = 0;
  for (std::int64_t v : *samples) sum += static_cast<double>(v);
  p.mean_us = sum / static_cast<double>(samples->size()) / 1e3;
  return p;
}

std::string PercentilesJson(const Percentiles& p) {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "{\"count\": %" PRIu64
                ", \"min\": %.3f, \"mean\": %.3f, \"p50\": %.3f, \"p90\": %.3f, \"p99\": %.3f, \"p99_9\": %.3f, "
                "\"max\": %.3f}",
                p.count, p.min_us, p.mean_us, p.p50_us, p.p90_us, p.p99_us, p.p999_us, p.max_us);
  return buf;
}

std::string JsonEscape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (static_cast<unsigned char>(ch) < 0x20) continue;
    out += ch;
  }
  return out;
}

void PrintLine(const char* name, const Percentiles& p) {
  std::printf("%-11s n %" PRIu64 "  p50 %.1f  p90 %.1f  p99 %.1f  p99.9 %.1f  max %.1f  (min %.1f, mean %.1f) us\n",
              name, p.count, p.p50_us, p.p90_us, p.p99_us, p.p999_us, p.max_us, p.min_us, p.mean_us);
}

// The measuring client: Open() checks the options and opens the socket (2,
// the reason printed, when it cannot), Run() makes --warmup + --count
// exchanges at absolute deadlines, then Report() prints the result and
// writes --samples-out and --json; its exit status is 1 when a reply was
// lost, 2 when a file cannot be written. Everything the loop touches is
// allocated before it starts (the sample vectors reserved for --count).
class Client {
 public:
  explicit Client(const Options& o) : o_(o) {}

  int Open() {
    UdpConfig config;
    config.bind_address = o_.bind;
    if (!xvert::link::ParseEndpoint(o_.to, &config.peer_address, &config.peer_port)) {
      std::fprintf(stderr, "xvert_udp_pingpong: --to '%s' is not IPv4 address:port\n", o_.to.c_str());
      return 2;
    }
    if (o_.size < kHeaderBytes || o_.size > kMaxDatagram) {
      std::fprintf(stderr, "xvert_udp_pingpong: --size %zu out of range %zu..%zu\n", o_.size, kHeaderBytes,
                   kMaxDatagram);
      return 2;
    }
    if (!(o_.rate_hz > 0 && o_.rate_hz <= 100'000)) {
      std::fprintf(stderr, "xvert_udp_pingpong: --rate %g out of range (0, 100000]\n", o_.rate_hz);
      return 2;
    }
    std::string error;
    udp_ = UdpTransport::Open(config, &error);
    if (!udp_) {
      std::fprintf(stderr, "xvert_udp_pingpong: %s\n", error.c_str());
      return 2;
    }
    sfd_ = xvert::udp_tools::StopSignalFd();
    dma_.emplace(o_.dma_latency_us);
    Prepare();
    placement_ = ApplyPlacement(o_.cpu, o_.fifo);
    return 0;
  }

  void Run() {
    const auto period_ns = static_cast<std::int64_t>(1e9 / o_.rate_hz);
    const std::uint64_t total = o_.warmup + o_.count;
    t0_ = xvert::rt::MonotonicNs() + 10'000'000;
    for (std::uint64_t k = 0; k < total && !interrupted_; ++k) {
      const std::int64_t deadline = t0_ + static_cast<std::int64_t>(k) * period_ns;
      xvert::rt::SleepUntilNs(deadline);
      const std::int64_t t_send = xvert::rt::MonotonicNs();
      if (!Send(k, t_send)) {
        ++send_failed_;
        continue;
      }
      const bool answered = AwaitReply(k, t_send, deadline + period_ns);
      if (!answered && k >= o_.warmup && !interrupted_) {
        ++lost_;
        if (!o_.samples_out.empty()) samples_.push_back({k, t_send - t0_, -1, -1, -1});
      }
    }
  }

  int Report() {
    Percentiles user = Summarise(&rtt_user_);
    Percentiles kernel = Summarise(&rtt_kernel_);
    Percentiles proc = Summarise(&fc_proc_);
    const auto c = udp_->counters();
    std::printf("xvert_udp_pingpong client: to %s, %g Hz, %zu B, %" PRIu64 " exchanges (+%" PRIu64
                " warm-up)%s; client %s\n",
                o_.to.c_str(), o_.rate_hz, o_.size, o_.count, o_.warmup, interrupted_ ? ", interrupted" : "",
                placement_.c_str());
    if (dma_->active()) std::printf("cpu_dma_latency request: %d us\n", dma_->latency_us());
    if (!dma_->note().empty()) std::printf("%s\n", dma_->note().c_str());
    PrintLine("rtt_user", user);
    PrintLine("rtt_kernel", kernel);
    if (o_.fc_protocol) PrintLine("fc_proc", proc);
    std::printf("lost %" PRIu64 " late %" PRIu64 " foreign %" PRIu64 " send_failed %" PRIu64 " kernel_stamped %" PRIu64
                " rejected_source %" PRIu64 " kernel_dropped %" PRIu64 "\n",
                lost_, late_, foreign_, send_failed_, kernel_stamped_, c.rejected_source, c.kernel_dropped);
    if (!o_.samples_out.empty() && !WriteSamples()) return 2;
    if (!o_.json.empty() && !WriteJson(user, kernel, proc)) return 2;
    return lost_ > 0 ? 1 : 0;
  }

 private:
  void Prepare() {
    rtt_user_.reserve(o_.count);
    rtt_kernel_.reserve(o_.count);
    if (o_.fc_protocol) fc_proc_.reserve(o_.count);
    out_.assign(o_.fc_protocol ? xvert::link::kDownlinkSize : o_.size, 0x5A);
    in_.resize(kMaxDatagram);
    // --fc-protocol: a hover frame at 1 m, the same every time but for seq and
    // the send time; run_id from the clock, so that each run is a new one.
    frame_.run_id = static_cast<std::uint32_t>(xvert::rt::MonotonicNs() / 1000) | 1u;
    frame_.acc_mps2[0] = 9.81f;
    frame_.sonar_m = 1.0f;
    frame_.pd_ref_m = -1.0f;
    frame_.q_ref[0] = frame_.q_ref[2] = 0.70710678f;
    if (!o_.samples_out.empty()) samples_.reserve(o_.count);
  }

  // Exchange k's datagram, stamped t_send; false when the send failed.
  bool Send(std::uint64_t k, std::int64_t t_send) {
    if (o_.fc_protocol) {
      frame_.seq = static_cast<std::uint32_t>(k);
      frame_.send_time_ns = static_cast<std::uint64_t>(t_send);
      xvert::link::EncodeDownlink(frame_, out_.data(), out_.size());
    } else {
      std::memcpy(out_.data(), &k, sizeof k);
      std::memcpy(out_.data() + 8, &t_send, sizeof t_send);
    }
    return udp_->Send(out_.data(), out_.size());
  }

  // Waits until next_deadline for exchange k's reply (others are late or
  // foreign); true when it came. A stop signal sets interrupted_.
  bool AwaitReply(std::uint64_t k, std::int64_t t_send, std::int64_t next_deadline) {
    for (;;) {
      UdpTransport::Datagram d;
      if (udp_->Receive(in_.data(), in_.size(), &d)) {
        if (OnDatagram(k, t_send, d)) return true;
        continue;
      }
      const std::int64_t remaining = next_deadline - xvert::rt::MonotonicNs();
      if (remaining <= 0) return false;
      pollfd fds[2] = {{udp_->fd(), POLLIN, 0}, {sfd_, POLLIN, 0}};
      const timespec ts = xvert::rt::NsToTimespec(remaining);
      if (ppoll(fds, 2, &ts, nullptr) > 0 && fds[1].revents != 0) {
        interrupted_ = true;
        return false;
      }
    }
  }

  // One datagram while exchange k waits: true when it is k's reply (then
  // recorded, past the warm-up).
  bool OnDatagram(std::uint64_t k, std::int64_t t_send, const UdpTransport::Datagram& d) {
    const std::int64_t t_user = xvert::rt::MonotonicNs();
    std::uint64_t seq = 0;
    std::int64_t proc_ns = 0;
    if (o_.fc_protocol) {
      xvert::link::Uplink u{};
      if (d.truncated || xvert::link::DecodeUplink(in_.data(), d.len, &u) != xvert::link::DecodeError::kOk ||
          u.run_id != frame_.run_id) {
        ++foreign_;
        return false;
      }
      seq = u.echo_seq;
      proc_ns = u.fc_proc_ns;
    } else {
      if (d.len < kHeaderBytes) {
        ++foreign_;
        return false;
      }
      std::memcpy(&seq, in_.data(), sizeof seq);
    }
    if (seq != (o_.fc_protocol ? k & 0xFFFFFFFFu : k)) {
      if (seq < k) {
        ++late_;
      } else {
        ++foreign_;
      }
      return false;
    }
    if (k >= o_.warmup) Record(k, t_send, t_user, proc_ns, d);
    return true;
  }

  void Record(std::uint64_t k, std::int64_t t_send, std::int64_t t_user, std::int64_t proc_ns,
              const UdpTransport::Datagram& d) {
    rtt_user_.push_back(t_user - t_send);
    if (o_.fc_protocol) fc_proc_.push_back(proc_ns);
    if (d.kernel_timestamp) {
      ++kernel_stamped_;
      rtt_kernel_.push_back(d.rx_mono_ns - t_send);
    }
    if (!o_.samples_out.empty()) {
      samples_.push_back({k, t_send - t0_, t_user - t_send, d.kernel_timestamp ? d.rx_mono_ns - t_send : -1,
                          o_.fc_protocol ? proc_ns : -1});
    }
  }

  bool WriteSamples() const {
    std::FILE* f = std::fopen(o_.samples_out.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "xvert_udp_pingpong: cannot write --samples-out %s\n", o_.samples_out.c_str());
      return false;
    }
    std::fprintf(f, "seq,send_offset_ns,rtt_user_ns,rtt_kernel_ns,fc_proc_ns\n");
    for (const Sample& x : samples_) {
      std::fprintf(f, "%" PRIu64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 "\n", x.seq, x.send_offset_ns,
                   x.rtt_user_ns, x.rtt_kernel_ns, x.fc_proc_ns);
    }
    std::fclose(f);
    return true;
  }

  bool WriteJson(const Percentiles& user, const Percentiles& kernel, const Percentiles& proc) const {
    char head[512];
    std::snprintf(head, sizeof head,
                  "{\"tool\": \"xvert_udp_pingpong\", \"to\": \"%s\", \"rate_hz\": %g, \"size_bytes\": %zu, "
                  "\"count\": %" PRIu64 ", \"warmup\": %" PRIu64 ", \"cpu\": %d, \"fifo_priority\": %d, "
                  "\"dma_latency_us\": %d, ",
                  JsonEscape(o_.to).c_str(), o_.rate_hz, o_.size, o_.count, o_.warmup, o_.cpu, o_.fifo,
                  dma_->active() ? dma_->latency_us() : -1);
    char tail[512];
    std::snprintf(tail, sizeof tail,
                  ", \"lost\": %" PRIu64 ", \"late\": %" PRIu64 ", \"foreign\": %" PRIu64 ", \"send_failed\": %" PRIu64
                  ", \"kernel_stamped\": %" PRIu64 ", \"interrupted\": %s}\n",
                  lost_, late_, foreign_, send_failed_, kernel_stamped_, interrupted_ ? "true" : "false");
    const std::string json = std::string(head) + "\"placement\": \"" + JsonEscape(placement_) +
                             "\", \"rtt_user_us\": " + PercentilesJson(user) +
                             ", \"rtt_kernel_us\": " + PercentilesJson(kernel) +
                             (o_.fc_protocol ? ", \"fc_protocol\": true, \"fc_proc_us\": " + PercentilesJson(proc) : "") +
                             tail;
    if (o_.json == "-") {
      std::fputs(json.c_str(), stdout);
      return true;
    }
    std::ofstream f(o_.json);
    f << json;
    if (!f) {
      std::fprintf(stderr, "xvert_udp_pingpong: cannot write --json %s\n", o_.json.c_str());
      return false;
    }
    return true;
  }

  const Options& o_;
  std::unique_ptr<UdpTransport> udp_;
  int sfd_ = -1;
  std::optional<xvert::rt::CpuLatencyRequest> dma_;  // from Open() on
  std::string placement_;
  std::vector<std::int64_t> rtt_user_, rtt_kernel_, fc_proc_;
  std::vector<std::uint8_t> out_, in_;
  xvert::link::Downlink frame_{};
  std::vector<Sample> samples_;
  std::int64_t t0_ = 0;
  std::uint64_t lost_ = 0, late_ = 0, foreign_ = 0, send_failed_ = 0, kernel_stamped_ = 0;
  bool interrupted_ = false;
};

int RunClient(const Options& o) {
  Client client(o);
  if (const int rc = client.Open(); rc != 0) return rc;
  client.Run();
  return client.Report();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Bare UDP round-trip baseline (echo server / measuring client)"};
  app.add_flag("--server", o.server, "echo every datagram back to its sender");
  app.add_flag("--client", o.client, "send at --rate and measure round trips");
  app.add_option("--port", o.port, "server: UDP port to listen on");
  app.add_option("--bind", o.bind, "local IPv4 address (default 127.0.0.1)");
  app.add_option("--to", o.to, "client: server address:port");
  app.add_option("--rate", o.rate_hz, "client: exchanges per second")->check(CLI::PositiveNumber);
  app.add_option("--size", o.size, "client: datagram size in bytes (>= 16)");
  app.add_option("--count", o.count, "client: exchanges to record; server: echoes before exiting (0: until signal)");
  app.add_option("--warmup", o.warmup, "client: exchanges before recording");
  app.add_option("--cpu", o.cpu, "pin the thread to this CPU");
  app.add_option("--fifo", o.fifo, "SCHED_FIFO priority (1..99; with mlockall); 0: SCHED_OTHER")
      ->check(CLI::Range(0, 99));
  app.add_option("--dma-latency", o.dma_latency_us, "client: hold a /dev/cpu_dma_latency request (us)");
  app.add_option("--json", o.json, "client: write the result as JSON to FILE ('-': stdout)");
  app.add_option("--samples-out", o.samples_out, "client: write every exchange as CSV to FILE");
  app.add_flag("--fc-protocol", o.fc_protocol,
               "client: talk to a flight controller: valid downlinks out, uplinks back (--size is 96)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (o.server == o.client) {
    std::fprintf(stderr, "xvert_udp_pingpong: give exactly one of --server, --client\n");
    return 2;
  }
  if (o.server) {
    if (o.port == 0) {
      std::fprintf(stderr, "xvert_udp_pingpong: --server needs --port\n");
      return 2;
    }
    if (!app.count("--count")) o.count = 0;
    return RunServer(o);
  }
  if (o.to.empty()) {
    std::fprintf(stderr, "xvert_udp_pingpong: --client needs --to ADDR:PORT\n");
    return 2;
  }
  return RunClient(o);
}
