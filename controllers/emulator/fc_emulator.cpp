// xvert_fc_emulator: the flight controller of the HITL rig emulated on
// Linux. The same portable code as the Nano 33 IoT firmware
// (xvert::ctrl::FlightController) behind the same FC-link protocol
// (xvert/link/protocol.hpp, drivers/PROTOCOL.md) over UDP, or over CAN / CAN
// FD with --transport can (frames as drivers/PROTOCOL.md, "CAN mapping"
// prescribes: the downlink reassembled, the reply fragmented), so that hil_server
// and rt_sim can run HITL without the board, and so that the board's
// behaviour on the link (echoes, counters, boot_id, drops) has a reference.
//
// Per datagram (over CAN: per reassembled downlink, stamped with the kernel's
// receive time of its last fragment), as the firmware does
// (controllers/arduino/xvert_fc/xvert_fc.ino):
//   1. decode; on any DecodeError drop it, count it by reason, do not reply;
//   2.-3. the exchange every FC of the rig shares (xvert/fc/exchange.hpp): on
//      the first valid frame of a new run_id, Reset(q_hover, sonar_m);
//      FlightController::Step(z, y_ref); the reply's fields;
//   4. optionally wait so that receive-to-send mimics the Cortex-M0+ and the
//      W5500 (--proc-delay-us D, --proc-jitter-us J: D + U[0, J), seeded;
//      --m0-time TABLE adds the modelled Cortex-M0+ time of the same step of
//      the benchmark flight, from the table scripts/firmware_cycles.sh
//      writes: frame n of a run waits for the time of the flight's step n);
//   5. fc_proc_ns = now - the datagram's receive timestamp (the kernel's
//      SO_TIMESTAMPNS stamp unless --user-rx-timestamps), measured just
//      before encoding and sending;
//   6. reply to the source of that datagram (over CAN: on the uplink id,
//      fragment headers carrying echo_seq mod 8); loop_counter +1 per reply.
// boot_id is random and non-zero at start; the first reply after a boot has
// the estimator_reset flag. --reboot-after N simulates a reboot after every
// N replies since the last boot (test aid): new boot_id, loop_counter back
// to 0, estimator and controller Reset, the run forgotten.
//
// Threads: one. The receive loop runs on the main thread, optionally as
// SCHED_FIFO (--fifo PRIO) and pinned (--cpu C). It never allocates after
// start-up; it writes to stderr only on the first drop of each kind and on a
// newly rejected source (rare, and off with --quiet). The summary line and
// the stats JSON are written after the loop ends (--duration, SIGINT or
// SIGTERM).
#include <arpa/inet.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/fc/exchange.hpp"
#include "xvert/link/can_link.hpp"
#include "xvert/link/can_transport.hpp"
#include "xvert/link/protocol.hpp"
#include "xvert/link/udp_transport.hpp"
#include "xvert/rig/rig_config.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/process_memory.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert/rt/run_metadata.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/experiment.hpp"
#include "xvert/sim/simulator.hpp"

namespace {

namespace ctrl = xvert::ctrl;
namespace fc = xvert::fc;
namespace link = xvert::link;
namespace rt = xvert::rt;
namespace sim = xvert::sim;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnSignal(int) { g_stop = 1; }

// Sleep until this long before the processing deadline, then spin: a timer
// wake-up is late by tens of microseconds (ARCHITECTURE.md, "What this
// machine allows"), a spin is not.
constexpr std::int64_t kSpinNs = 200'000;
// How long one wait for a datagram lasts before the stop flag and the
// duration are looked at again.
constexpr std::int64_t kPollNs = 50'000'000;
constexpr std::size_t kRxCapacity = 2048;

bool ParseKind(const std::string& s, ctrl::ControllerKind* k) {
  if (s == "BNC" || s == "bnc") *k = ctrl::ControllerKind::kBnc;
  else if (s == "NDI" || s == "ndi") *k = ctrl::ControllerKind::kNdi;
  else if (s == "INDI" || s == "indi") *k = ctrl::ControllerKind::kIndi;
  else return false;
  return true;
}

// Counter label of a DecodeError: its ToString with spaces and dashes as
// underscores ("too short" -> "too_short"), so labels follow the codec.
std::string ReasonKey(link::DecodeError e) {
  std::string s = link::ToString(e);
  for (char& c : s) {
    if (c == ' ' || c == '-') c = '_';
  }
  return s;
}

// --m0-time: the modelled Cortex-M0+ time of the firmware's per-datagram
// work (DecodeDownlink + Step + EncodeUplink) at each timed step of the
// benchmark flight, as controllers/firmware/m0_cycles.py writes it
// (build/firmware_cycles/m0_time_<controller>.csv): '#' lines "key,value"
// (controller, f_cpu_hz, every), a header, then "k,t_s,cycles,...", k = 0,
// every, 2 every, ... Frame n of a run (counted from its first frame) gets
// the time of row n / every, wrapping around after the last row.
struct M0Time {
  std::string path;
  std::string controller;
  double f_cpu_hz = 0.0;
  std::uint64_t every = 0;
  std::vector<std::int64_t> step_ns;
  std::int64_t p50_ns = 0;
  std::int64_t max_ns = 0;
  bool enabled() const { return !step_ns.empty(); }
};

bool LoadM0Time(const std::string& path, M0Time* t, std::string* err) {
  std::ifstream in(path);
  if (!in) {
    *err = "cannot open " + path;
    return false;
  }
  t->path = path;
  std::string line;
  std::uint64_t row = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      const std::string kv = line.substr(line.find_first_not_of("# "));
      const std::size_t comma = kv.find(',');
      if (comma == std::string::npos) continue;
      const std::string key = kv.substr(0, comma), value = kv.substr(comma + 1);
      try {
        if (key == "controller") t->controller = value;
        else if (key == "f_cpu_hz") t->f_cpu_hz = std::stod(value);
        else if (key == "every") t->every = std::stoull(value);
      } catch (const std::exception&) {
        *err = path + ": bad '" + key + "' line";
        return false;
      }
      continue;
    }
    if (line.rfind("k,", 0) == 0) continue;  // the column header
    std::istringstream ss(line);
    std::string k_s, t_s, cycles_s;
    if (!std::getline(ss, k_s, ',') || !std::getline(ss, t_s, ',') || !std::getline(ss, cycles_s, ',')) {
      *err = path + ": bad row '" + line + "'";
      return false;
    }
    try {
      const std::uint64_t k = std::stoull(k_s);
      const double cycles = std::stod(cycles_s);
      if (t->every == 0 || t->f_cpu_hz <= 0.0) {
        *err = path + ": rows before the 'every' and 'f_cpu_hz' lines";
        return false;
      }
      if (k != row * t->every || !(cycles > 0.0)) {
        *err = path + ": row " + std::to_string(row) + " has k " + k_s + " (expected " +
               std::to_string(row * t->every) + ") or cycles " + cycles_s;
        return false;
      }
      t->step_ns.push_back(static_cast<std::int64_t>(cycles * 1e9 / t->f_cpu_hz + 0.5));
    } catch (const std::exception&) {
      *err = path + ": bad row '" + line + "'";
      return false;
    }
    ++row;
  }
  if (t->step_ns.empty() || t->controller.empty()) {
    *err = path + ": no controller line or no rows";
    return false;
  }
  std::vector<std::int64_t> sorted = t->step_ns;
  std::sort(sorted.begin(), sorted.end());
  t->p50_ns = sorted[(sorted.size() - 1) / 2];
  t->max_ns = sorted.back();
  return true;
}

// The exit summary's note on --m0-time ("" without it).
std::string M0AppliedNote(const rt::LatencyHistogram& h) {
  const rt::LatencySummary m = h.Summary();
  if (m.count == 0) return "";
  char buf[160];
  std::snprintf(buf, sizeof buf, "; modelled M0+ time waited for by %llu replies: p50 %.1f us, max %.1f us",
                static_cast<unsigned long long>(m.count), static_cast<double>(m.p50_ns) * 1e-3,
                static_cast<double>(m.max_ns) * 1e-3);
  return buf;
}

std::string FormatSource(const sockaddr_in& a) {
  const std::uint32_t ip = ntohl(a.sin_addr.s_addr);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%u.%u.%u.%u:%u", ip >> 24, (ip >> 16) & 0xFFu, (ip >> 8) & 0xFFu, ip & 0xFFu,
                static_cast<unsigned>(ntohs(a.sin_port)));
  return buf;
}

// The emulated board: the flight controller, its boot identity and its
// counters. Step() is real-time safe (no allocation, no system call other
// than clock reads, the optional sleep and the send).
class EmulatedFc {
 public:
  struct Options {
    std::int64_t proc_delay_ns = 0;
    std::int64_t proc_jitter_ns = 0;
    std::uint64_t seed = 1;
    std::uint64_t reboot_after = 0;  // 0: never
    std::int64_t reboot_downtime_ns = 0;  // after a reboot, deaf for this long (a real board boots)
    bool quiet = false;
    const M0Time* m0_time = nullptr;  // --m0-time: the modelled M0+ time of each step (null: none)
  };

  struct Stats {
    std::uint64_t datagrams = 0;  // from the accepted source, malformed ones included
    std::uint64_t valid = 0;
    std::uint64_t replies = 0;
    std::uint64_t send_failed = 0;
    std::uint64_t run_resets = 0;  // Reset() on a new run_id
    std::uint64_t boots = 1;
    std::uint64_t dropped_booting = 0;  // datagrams that arrived during a reboot's downtime
    std::array<std::uint64_t, link::kDecodeErrorCount> drops{};  // by DecodeError (kOk unused)
    rt::LatencyHistogram proc_ns;
    rt::LatencyHistogram proc_window_ns;  // since the last soak summary (ResetWindow)
    rt::LatencyHistogram m0_ns;           // --m0-time: the modelled M0+ time each reply waited for
    std::int64_t m0_total_ns = 0;         // ... and their sum (exact: the histogram rounds)
    std::uint64_t drops_total() const {
      std::uint64_t n = 0;
      for (std::uint64_t d : drops) n += d;
      return n;
    }
  };

  EmulatedFc(const ctrl::FlightControllerParams& p, const Options& o) : opt_(o), jitter_rng_(o.seed) {
    config_error_ = fc_.Configure(p);
    Boot();
  }

  const char* config_error() const { return config_error_; }
  std::uint32_t boot_id() const { return state_.boot_id; }
  std::uint32_t first_boot_id() const { return first_boot_id_; }
  const Stats& stats() const { return stats_; }
  void ResetWindow() { stats_.proc_window_ns.Reset(); }

  // One received downlink, whatever carried it.
  struct Received {
    const std::uint8_t* buf = nullptr;
    std::size_t len = 0;
    std::size_t wire_len = 0;
    bool truncated = false;
    std::int64_t rx_mono_ns = 0;
    const sockaddr_in* source = nullptr;  // UDP; null over CAN
  };

  // One received datagram: decode, step, wait, reply. Real-time safe.
  void Handle(link::UdpTransport& udp, const std::uint8_t* buf, const link::UdpTransport::Datagram& dg) {
    const Received m{buf, dg.len, dg.wire_len, dg.truncated, dg.rx_mono_ns, &dg.source};
    HandleMessage(m, [&](const std::uint8_t* tx, std::size_t n, std::uint32_t) { return udp.SendTo(dg.source, tx, n); });
  }

  // The same for any transport: send(bytes, len, echo_seq) puts the reply on
  // the link and says whether it went out. Real-time safe if send is.
  template <typename SendFn>
  void HandleMessage(const Received& dg, SendFn&& send) {
    ++stats_.datagrams;
    if (dg.rx_mono_ns < booting_until_ns_) {
      ++stats_.dropped_booting;  // the board is still booting: nobody listens
      return;
    }
    link::Downlink d;
    const link::DecodeError e = dg.truncated ? link::DecodeError::kTooLong : link::DecodeDownlink(dg.buf, dg.len, &d);
    if (e != link::DecodeError::kOk) {
      Drop(e, dg);
      return;
    }
    ++stats_.valid;

    link::Uplink u;
    if (fc::Exchange(fc_, state_, d, &u).new_run) {
      ++stats_.run_resets;
      run_frame_ = 0;
    }

    std::int64_t target_ns = 0;
    bool wait = false;
    if (opt_.m0_time != nullptr) {
      const std::vector<std::int64_t>& t = opt_.m0_time->step_ns;
      const std::int64_t m0 = t[(run_frame_ / opt_.m0_time->every) % t.size()];
      stats_.m0_ns.Record(m0);
      stats_.m0_total_ns += m0;
      target_ns += m0;
      wait = true;
    }
    ++run_frame_;
    if (opt_.proc_delay_ns > 0 || opt_.proc_jitter_ns > 0) {
      target_ns += ProcessingTarget();
      wait = true;
    }
    if (wait) WaitUntil(dg.rx_mono_ns + target_ns);
    const std::int64_t proc = rt::MonotonicNs() - dg.rx_mono_ns;
    u.fc_proc_ns = static_cast<std::uint32_t>(std::clamp<std::int64_t>(proc, 1, 0xFFFFFFFF));
    std::uint8_t tx[link::kUplinkSize];
    const std::size_t n = link::EncodeUplink(u, tx, sizeof tx);
    if (send(tx, n, u.echo_seq)) {
      ++stats_.replies;
      ++replies_since_boot_;
      stats_.proc_ns.Record(proc);
      stats_.proc_window_ns.Record(proc);
    } else {
      ++stats_.send_failed;
    }
    if (opt_.reboot_after > 0 && replies_since_boot_ >= opt_.reboot_after) {
      Boot();
      ++stats_.boots;
      booting_until_ns_ = rt::MonotonicNs() + opt_.reboot_downtime_ns;
    }
  }

 private:
  // Power-on: a new random boot_id (never 0, never the previous one), the
  // loop counter at 0, the estimators and laws at rest, no run known.
  void Boot() {
    std::uint32_t id = 0;
    while (id == 0 || id == state_.boot_id) id = static_cast<std::uint32_t>(entropy_()) ^ static_cast<std::uint32_t>(rt::MonotonicNs());
    fc::Boot(fc_, state_, id);
    if (first_boot_id_ == 0) first_boot_id_ = id;
    replies_since_boot_ = 0;
    run_frame_ = 0;
  }

  std::int64_t ProcessingTarget() {
    std::int64_t t = opt_.proc_delay_ns;
    if (opt_.proc_jitter_ns > 0) {
      std::uniform_int_distribution<std::int64_t> jitter(0, opt_.proc_jitter_ns - 1);
      t += jitter(jitter_rng_);
    }
    return t;
  }

  static void WaitUntil(std::int64_t deadline_ns) {
    if (deadline_ns - rt::MonotonicNs() > kSpinNs) rt::SleepUntilNs(deadline_ns - kSpinNs);
    while (rt::MonotonicNs() < deadline_ns) {
    }
  }

  void Drop(link::DecodeError e, const Received& dg) {
    const auto i = static_cast<std::size_t>(e);
    if (stats_.drops[i]++ == 0 && !opt_.quiet) {
      std::fprintf(stderr, "xvert_fc_emulator: dropped %zu-byte datagram from %s: %s (further ones counted, not printed)\n",
                   dg.wire_len, dg.source != nullptr ? FormatSource(*dg.source).c_str() : "the CAN bus",
                   link::ToString(e));
    }
  }

  Options opt_;
  ctrl::FlightController fc_;
  const char* config_error_ = nullptr;
  std::mt19937_64 jitter_rng_;
  std::random_device entropy_;  // the emulator's "hardware random source" for boot_id (opened once, at start-up)
  fc::ExchangeState state_;  // boot_id, loop_counter, the run
  std::uint32_t first_boot_id_ = 0;
  std::uint64_t replies_since_boot_ = 0;
  std::int64_t booting_until_ns_ = 0;
  std::uint64_t run_frame_ = 0;  // valid frames since the run began (--m0-time's step)
  Stats stats_;
};

bool WriteStatsJson(const std::string& path, const std::string& config_json, const EmulatedFc& fc,
                    const link::UdpTransport::Counters& c, double elapsed_s, bool interrupted) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  const EmulatedFc::Stats& s = fc.stats();
  const rt::LatencySummary p = s.proc_ns.Summary();
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const auto l = [](std::int64_t v) { return static_cast<long long>(v); };
  std::fprintf(f, "{\n%s", config_json.c_str());
  std::fprintf(f, "  \"elapsed_s\": %.3f,\n  \"interrupted\": %s,\n", elapsed_s, interrupted ? "true" : "false");
  std::fprintf(f, "  \"dropped_booting\": %llu,\n", static_cast<unsigned long long>(fc.stats().dropped_booting));
  std::fprintf(f, "  \"first_boot_id\": %u,\n  \"boot_id\": %u,\n  \"boots\": %llu,\n", fc.first_boot_id(), fc.boot_id(),
               u(s.boots));
  std::fprintf(f, "  \"datagrams\": %llu,\n  \"valid\": %llu,\n  \"replies\": %llu,\n  \"send_failed\": %llu,\n",
               u(s.datagrams), u(s.valid), u(s.replies), u(s.send_failed));
  std::fprintf(f, "  \"run_resets\": %llu,\n  \"dropped\": %llu,\n  \"drops\": {", u(s.run_resets), u(s.drops_total()));
  bool first = true;
  for (std::size_t i = 1; i < link::kDecodeErrorCount; ++i) {
    std::fprintf(f, "%s\n    \"%s\": %llu", first ? "" : ",", ReasonKey(static_cast<link::DecodeError>(i)).c_str(),
                 u(s.drops[i]));
    first = false;
  }
  std::fprintf(f, "\n  },\n");
  std::fprintf(f, "  \"transport\": {\"received\": %llu, \"rejected_source\": %llu, \"truncated\": %llu, "
               "\"kernel_dropped\": %llu, \"receive_errors\": %llu, \"sent\": %llu, \"send_failed\": %llu},\n",
               u(c.received), u(c.rejected_source), u(c.truncated), u(c.kernel_dropped), u(c.receive_errors), u(c.sent),
               u(c.send_failed));
  const rt::LatencySummary m = s.m0_ns.Summary();
  std::fprintf(f, "  \"m0_time_applied_ns\": {\"count\": %llu, \"total\": %lld, \"min\": %lld, \"p50\": %lld, "
               "\"p99\": %lld, \"max\": %lld},\n",
               u(m.count), l(s.m0_total_ns), l(m.min_ns), l(m.p50_ns), l(m.p99_ns), l(m.max_ns));
  std::fprintf(f, "  \"proc_ns\": {\"count\": %llu, \"min\": %lld, \"p50\": %lld, \"p90\": %lld, \"p99\": %lld, "
               "\"p999\": %lld, \"max\": %lld}\n}\n",
               u(p.count), l(p.min_ns), l(p.p50_ns), l(p.p90_ns), l(p.p99_ns), l(p.p999_ns), l(p.max_ns));
  const bool ok = !std::ferror(f);
  return std::fclose(f) == 0 && ok;
}

// Soak summaries (--summary-every-s): a text line on stderr and a JSON line
// per window, with the window's and the run's counts and processing times
// and the RSS. Formats into stack buffers: no allocation in the loop.
struct SummaryWriter {
  std::FILE* jsonl = nullptr;
  std::uint64_t index = 0;
  std::int64_t t0_ns = 0, last_ns = 0;
  std::uint64_t datagrams = 0, valid = 0, replies = 0, dropped = 0, send_failed = 0, boots = 0;

  void Write(const EmulatedFc& fc, bool final_window) {
    const std::int64_t now = rt::MonotonicNs();
    const EmulatedFc::Stats& s = fc.stats();
    const rt::LatencySummary w = s.proc_window_ns.Summary(), a = s.proc_ns.Summary();
    const rt::ProcessMemory mem = rt::ReadProcessMemory();
    const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    const auto l = [](std::int64_t v) { return static_cast<long long>(v); };
    const double window_s = static_cast<double>(now - last_ns) * 1e-9;
    std::fprintf(stderr,
                 "[fc] summary %llu%s: %.0f s, datagrams %llu (total %llu), replies %llu (total %llu), dropped %llu, "
                 "send failed %llu | proc [us] window p50 %.1f p99 %.1f max %.1f, total p99 %.1f max %.1f | RSS %.1f MiB\n",
                 u(index), final_window ? " (final)" : "", window_s, u(s.datagrams - datagrams), u(s.datagrams),
                 u(s.replies - replies), u(s.replies), u(s.drops_total() - dropped), u(s.send_failed - send_failed),
                 static_cast<double>(w.p50_ns) * 1e-3, static_cast<double>(w.p99_ns) * 1e-3,
                 static_cast<double>(w.max_ns) * 1e-3, static_cast<double>(a.p99_ns) * 1e-3,
                 static_cast<double>(a.max_ns) * 1e-3, static_cast<double>(mem.rss_kib) / 1024.0);
    if (jsonl != nullptr) {
      const char* kCounts = "\"datagrams\": %llu, \"valid\": %llu, \"replies\": %llu, \"dropped\": %llu, "
                            "\"send_failed\": %llu, \"boots\": %llu";
      const char* kProc = "{\"count\": %llu, \"min_ns\": %lld, \"p50_ns\": %lld, \"p90_ns\": %lld, "
                          "\"p99_ns\": %lld, \"p999_ns\": %lld, \"max_ns\": %lld}";
      std::fprintf(jsonl,
                   "{\"process\": \"fc_emulator\", \"type\": \"summary\", \"index\": %llu, \"final\": %s, "
                   "\"unix_s\": %.3f, \"elapsed_s\": %.3f, \"window_s\": %.3f, \"rss_kib\": %lld, "
                   "\"hwm_kib\": %lld, \"window\": {",
                   u(index), final_window ? "true" : "false", static_cast<double>(rt::RealtimeNs()) * 1e-9,
                   static_cast<double>(now - t0_ns) * 1e-9, window_s, l(mem.rss_kib), l(mem.hwm_kib));
      std::fprintf(jsonl, kCounts, u(s.datagrams - datagrams), u(s.valid - valid), u(s.replies - replies),
                   u(s.drops_total() - dropped), u(s.send_failed - send_failed), u(s.boots - boots));
      std::fputs(", \"proc\": ", jsonl);
      std::fprintf(jsonl, kProc, u(w.count), l(w.min_ns), l(w.p50_ns), l(w.p90_ns), l(w.p99_ns), l(w.p999_ns),
                   l(w.max_ns));
      std::fputs("}, \"total\": {", jsonl);
      std::fprintf(jsonl, kCounts, u(s.datagrams), u(s.valid), u(s.replies), u(s.drops_total()), u(s.send_failed),
                   u(s.boots));
      std::fputs(", \"proc\": ", jsonl);
      std::fprintf(jsonl, kProc, u(a.count), l(a.min_ns), l(a.p50_ns), l(a.p90_ns), l(a.p99_ns), l(a.p999_ns),
                   l(a.max_ns));
      std::fputs("}}\n", jsonl);
      std::fflush(jsonl);
    }
    ++index;
    last_ns = now;
    datagrams = s.datagrams;
    valid = s.valid;
    replies = s.replies;
    dropped = s.drops_total();
    send_failed = s.send_failed;
    boots = s.boots;
  }
};

// --transport can: the loop over a SocketCAN interface. The downlink's
// frames are reassembled (frames of the uplink id, i.e. another FC on the
// bus, are counted as rejected source), each complete downlink is handled
// as a datagram would be, and the reply goes out as frames on the uplink id.
// (No soak summaries over CAN yet.)
struct CanRun {
  link::CanConfig can;
  int fifo = 0, cpu = -1;
  double duration_s = 0.0;
  bool quiet = false;
  std::string stats_json;
  std::string config_json;  // the common "key": value lines of the stats JSON
  std::string m0_note;      // --m0-time, for the start-up line ("" without it)
};

int RunOverCan(EmulatedFc& fc, const CanRun& a) {
  std::string err;
  std::unique_ptr<link::CanTransport> can = link::CanTransport::Open(a.can, &err);
  if (!can) {
    std::fprintf(stderr, "xvert_fc_emulator: %s\n", err.c_str());
    return 2;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  rt::RealtimeGrant grant;
  if (a.fifo > 0) {
    rt::RealtimeRequest req;
    req.priority = a.fifo;
    req.cpu = a.cpu;
    grant = rt::EnterRealtime(req);
    if (!grant.note.empty()) std::fprintf(stderr, "xvert_fc_emulator: %s\n", grant.note.c_str());
  } else if (a.cpu >= 0) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(a.cpu, &one);
    if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0) {
      grant.pinned = true;
      grant.cpu = a.cpu;
    } else {
      std::fprintf(stderr, "xvert_fc_emulator: pinning to CPU %d refused\n", a.cpu);
    }
  }
  if (!a.quiet) {
    std::printf("xvert_fc_emulator: over CAN %s (%s, downlink id 0x%03X, uplink id 0x%03X), boot_id 0x%08x%s\n",
                a.can.interface.c_str(), a.can.fd ? "FD" : "classic", link::CanDownlinkId(a.can.base_id),
                link::CanUplinkId(a.can.base_id), fc.boot_id(), a.m0_note.c_str());
    std::fflush(stdout);
  }

  // ---- The loop: real-time safe from here on.
  link::CanMessageReceiver rx(a.can.base_id, /*take_downlink=*/true, /*take_uplink=*/false);
  std::uint64_t reply_send_failed = 0;
  auto send = [&](const std::uint8_t* tx, std::size_t n, std::uint32_t echo_seq) {
    link::CanFrame frames[link::kCanMaxFragments];
    const std::size_t k = link::Fragment(tx, n, link::CanUplinkId(a.can.base_id),
                                         static_cast<std::uint8_t>(echo_seq & link::kCanSeqMask), a.can.fd, frames,
                                         link::kCanMaxFragments);
    for (std::size_t i = 0; i < k; ++i) {
      if (!can->Send(frames[i])) {
        ++reply_send_failed;  // the rest would not make a message: the server counts the frame lost
        return false;
      }
    }
    return k > 0;
  };
  const std::int64_t t0 = rt::MonotonicNs();
  const std::int64_t end = a.duration_s > 0.0 ? t0 + static_cast<std::int64_t>(a.duration_s * 1e9) : INT64_MAX;
  link::CanFrame f;
  std::int64_t rx_ns = 0;
  while (g_stop == 0) {
    const std::int64_t now = rt::MonotonicNs();
    if (now >= end) break;
    if (!can->WaitReadable(std::min(kPollNs, end - now))) continue;
    while (can->Receive(&f, &rx_ns)) {
      if (rx.Push(f) != link::CanDirection::kDownlink) continue;
      const EmulatedFc::Received m{rx.message(link::CanDirection::kDownlink), link::kDownlinkSize, link::kDownlinkSize,
                                   false, rx_ns, nullptr};
      fc.HandleMessage(m, send);
    }
  }
  const double elapsed_s = static_cast<double>(rt::MonotonicNs() - t0) * 1e-9;
  if (grant.fifo) rt::ReturnToNormal();

  // ---- Reporting.
  const EmulatedFc::Stats& s = fc.stats();
  const link::CanTransport::Counters cc = can->counters();
  const link::CanMessageReceiver::Counters rc = rx.counters();
  const link::Reassembler::Counters& d = rc.downlink;
  const rt::LatencySummary p = s.proc_ns.Summary();
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("xvert_fc_emulator: %llu downlinks, %llu valid, %llu replies, %llu dropped, %llu send failed; CAN frames "
              "received %llu, sent %llu (refused %llu), uplink id from another node %llu; reassembly: complete %llu, "
              "dropped incomplete %llu, duplicate %llu, out of order %llu, bad header %llu, wrong length %llu; "
              "proc p50 %.1f us p99 %.1f us max %.1f us, %llu boot(s), %llu run reset(s), %.1f s%s%s\n",
              u(s.datagrams), u(s.valid), u(s.replies), u(s.drops_total()), u(s.send_failed), u(cc.received), u(cc.sent),
              u(cc.send_failed), u(rc.foreign_id), u(d.complete), u(d.dropped_incomplete), u(d.duplicate_fragments),
              u(d.out_of_order_fragments), u(d.bad_header), u(d.wrong_length), static_cast<double>(p.p50_ns) * 1e-3,
              static_cast<double>(p.p99_ns) * 1e-3, static_cast<double>(p.max_ns) * 1e-3, u(s.boots), u(s.run_resets),
              elapsed_s, g_stop != 0 ? " (interrupted)" : "", M0AppliedNote(s.m0_ns).c_str());
  std::fflush(stdout);
  if (!a.stats_json.empty()) {
    link::UdpTransport::Counters c;
    c.received = cc.received;
    c.rejected_source = rc.foreign_id;
    c.receive_errors = cc.receive_errors;
    c.sent = cc.sent;
    c.send_failed = cc.send_failed;
    char can_json[640];
    std::snprintf(can_json, sizeof can_json,
                  "  \"can\": {\"interface\": %s, \"fd\": %s, \"base_id\": %u, \"foreign_id\": %llu, "
                  "\"reply_send_failed\": %llu, \"downlink_reassembly\": {\"complete\": %llu, \"dropped_incomplete\": "
                  "%llu, \"duplicate_fragments\": %llu, \"out_of_order_fragments\": %llu, \"bad_header\": %llu, "
                  "\"wrong_length\": %llu}},\n",
                  xvert::rt::JsonQuote(a.can.interface).c_str(), a.can.fd ? "true" : "false", a.can.base_id, u(rc.foreign_id),
                  u(reply_send_failed), u(d.complete), u(d.dropped_incomplete), u(d.duplicate_fragments),
                  u(d.out_of_order_fragments), u(d.bad_header), u(d.wrong_length));
    const std::string config = a.config_json + "  \"transport\": \"can\",\n" + can_json + "  \"sched_fifo\": " +
                               (grant.fifo ? "true" : "false") + ",\n" + "  \"cpu\": " +
                               std::to_string(grant.pinned ? grant.cpu : -1) + ",\n";
    if (!WriteStatsJson(a.stats_json, config, fc, c, elapsed_s, g_stop != 0)) {
      std::fprintf(stderr, "xvert_fc_emulator: --stats-json '%s': cannot write\n", a.stats_json.c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Emulated X-Vert flight controller: the portable FlightController behind the FC-link protocol over UDP"};
  const std::string root = XVERT_SOURCE_DIR;
  sim::ExperimentConfig cfg = sim::DefaultExperimentConfig(root);
  cfg.gains_path = root + "/config/gains/hitl.yaml";
  std::string bind = "127.0.0.1", server = "127.0.0.1", controller = "INDI", stats_json;
  std::uint16_t port = link::kDefaultFcPort;
  std::int64_t proc_delay_us = 0, proc_jitter_us = 0;
  std::uint64_t seed = 1, reboot_after = 0;
  double duration_s = 0.0;
  int fifo = 0, cpu = -1;
  bool quiet = false, user_rx_timestamps = false;
  app.add_option("--bind", bind, "local IPv4 address to listen on");
  app.add_option("--port", port, "local UDP port");
  app.add_option("--server", server, "the only accepted source address (replies go to each valid downlink's "
                                     "source); '' accepts any");
  app.add_option("--controller", controller, "BNC, NDI or INDI");
  app.add_option("--gains", cfg.gains_path, "gain preset (config/gains/*.yaml; default hitl); its dt_s must be "
                                           "the rig's loop period");
  std::string rig_path = root + "/config/rig.yaml";
  app.add_option("--rig", rig_path, "the rig (its loop.rate_hz is the rate the frames come at)");
  app.add_option("--vehicle", cfg.vehicle_path, "vehicle parameters (Appendix A)");
  app.add_option("--fc-vehicle", cfg.fc_vehicle_path,
                 "the vehicle as this flight controller knows it, the source of its model (default: --vehicle)");
  app.add_option("--proc-delay-us", proc_delay_us, "minimum receive-to-send time [us] (0: as fast as possible)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1'000'000}));
  app.add_option("--proc-jitter-us", proc_jitter_us, "extra receive-to-send time, uniform in [0, J) [us]")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1'000'000}));
  app.add_option("--seed", seed, "seed of the processing-time jitter");
  std::string m0_time_path;
  app.add_option("--m0-time", m0_time_path,
                 "delay each reply by the modelled Cortex-M0+ time of the same step of the benchmark flight, from "
                 "this table (scripts/firmware_cycles.sh: build/firmware_cycles/m0_time_<controller>.csv); added to "
                 "--proc-delay-us and --proc-jitter-us");
  app.add_option("--reboot-after", reboot_after, "simulate a reboot after every N replies since boot (0: never)");
  double reboot_downtime_ms = 0.0;
  app.add_option("--reboot-downtime-ms", reboot_downtime_ms, "after a simulated reboot, ignore frames for this long");
  app.add_option("--duration", duration_s, "run for S seconds (0: until SIGINT or SIGTERM)")->check(CLI::NonNegativeNumber);
  app.add_option("--fifo", fifo, "run the loop SCHED_FIFO at this priority, with mlockall (0: SCHED_OTHER)")
      ->check(CLI::Range(0, 99));
  app.add_option("--cpu", cpu, "pin the loop to this CPU (-1: not pinned)");
  app.add_flag("--user-rx-timestamps", user_rx_timestamps,
               "time from recvmsg's return instead of the kernel's receive stamp");
  app.add_flag("--quiet", quiet, "no start-up line and no per-drop lines (the summary is still printed)");
  app.add_option("--stats-json", stats_json, "write the counters and the processing-time percentiles here on exit");
  double summary_every_s = 0.0;
  std::string summary_jsonl;
  app.add_option("--summary-every-s", summary_every_s, "a soak summary line every S seconds (0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--summary-jsonl", summary_jsonl, "the soak summaries as JSON lines here");
  // The link: UDP (--bind, --port, --server) or CAN (drivers/PROTOCOL.md, "CAN mapping").
  std::string transport = "udp", can_base = "0x120";
  CanRun can_run;
  can_run.can.interface = "can0";
  app.add_option("--transport", transport, "the FC link: udp | can")->check(CLI::IsMember({"udp", "can"}));
  app.add_option("--can-if", can_run.can.interface, "CAN: the SocketCAN interface (e.g. can0, vcan0)");
  app.add_flag("--can-fd", can_run.can.fd, "CAN: CAN FD frames instead of classic 8-byte frames");
  app.add_option("--can-base-id", can_base, "CAN: the rig's base id, even (downlink base, uplink base + 1)");
  CLI11_PARSE(app, argc, argv);

  ctrl::ControllerKind kind;
  if (!ParseKind(controller, &kind)) {
    std::fprintf(stderr, "xvert_fc_emulator: --controller: unknown controller '%s' (BNC, NDI, INDI)\n", controller.c_str());
    return 2;
  }
  ctrl::FlightControllerParams params;
  std::string config_hash;
  try {
    const sim::LoadedExperiment e = sim::LoadExperiment(cfg);
    params = sim::MakeFlightControllerParams(e, kind);
    config_hash = e.config_hash;
    // The laws' filters and integrators are discretised at dt_s: stepped at
    // another rate they would run wrong, silently. The rig's rate is the one
    // rt_sim steps at (it refuses a preset that differs, as here).
    const xvert::rig::RigParams rig = xvert::rig::LoadRig(rig_path);
    const double gains_rate = 1.0 / sim::PeriodFromFloat(e.gains.dt_s);
    if (std::fabs(gains_rate - rig.rate_hz) > 1e-6 * rig.rate_hz) {
      std::fprintf(stderr,
                   "xvert_fc_emulator: %s: dt_s = %g s (%g Hz) does not match the rig's loop rate %g Hz (%s, "
                   "loop.rate_hz)\n",
                   cfg.gains_path.c_str(), double(e.gains.dt_s), gains_rate, rig.rate_hz, rig_path.c_str());
      return 2;
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "xvert_fc_emulator: %s\n", ex.what());
    return 2;
  }

  M0Time m0_time;
  if (!m0_time_path.empty()) {
    std::string err;
    if (!LoadM0Time(m0_time_path, &m0_time, &err)) {
      std::fprintf(stderr, "xvert_fc_emulator: --m0-time: %s\n", err.c_str());
      return 2;
    }
    if (m0_time.controller != ctrl::ToString(kind)) {
      std::fprintf(stderr, "xvert_fc_emulator: --m0-time: %s is the table of %s, not of --controller %s\n",
                   m0_time_path.c_str(), m0_time.controller.c_str(), ctrl::ToString(kind));
      return 2;
    }
  }
  // What the reports say about it.
  char m0_note[512] = "";
  std::string m0_json = "  \"m0_time\": null,\n";
  if (m0_time.enabled()) {
    std::snprintf(m0_note, sizeof m0_note,
                  ", + modelled M0+ time per step from %s (%s, %zu steps, every %llu frames: p50 %.1f us, max %.1f us)",
                  m0_time.path.c_str(), m0_time.controller.c_str(), m0_time.step_ns.size(),
                  static_cast<unsigned long long>(m0_time.every), static_cast<double>(m0_time.p50_ns) * 1e-3,
                  static_cast<double>(m0_time.max_ns) * 1e-3);
    m0_json = "  \"m0_time\": {\"table\": " + xvert::rt::JsonQuote(m0_time.path) +
              ", \"controller\": " + xvert::rt::JsonQuote(m0_time.controller) +
              ", \"steps\": " + std::to_string(m0_time.step_ns.size()) +
              ", \"every\": " + std::to_string(m0_time.every) +
              ", \"p50_ns\": " + std::to_string(m0_time.p50_ns) +
              ", \"max_ns\": " + std::to_string(m0_time.max_ns) + "},\n";
  }

  EmulatedFc::Options fo;
  fo.m0_time = m0_time.enabled() ? &m0_time : nullptr;
  fo.proc_delay_ns = proc_delay_us * 1000;
  fo.proc_jitter_ns = proc_jitter_us * 1000;
  fo.seed = seed;
  fo.reboot_after = reboot_after;
  fo.reboot_downtime_ns = static_cast<std::int64_t>(reboot_downtime_ms * 1e6);
  fo.quiet = quiet;
  EmulatedFc fc(params, fo);
  if (fc.config_error() != nullptr) {
    std::fprintf(stderr, "xvert_fc_emulator: %s: Configure() rejects parameter '%s'\n", cfg.gains_path.c_str(),
                 fc.config_error());
    return 2;
  }

  if (transport == "can") {
    std::size_t used = 0;
    unsigned long base = 0;
    try {
      base = std::stoul(can_base, &used, 0);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != can_base.size() || !link::IsValidCanBaseId(static_cast<std::uint32_t>(base))) {
      std::fprintf(stderr, "xvert_fc_emulator: --can-base-id '%s' must be an even id at most 0x7FE\n", can_base.c_str());
      return 2;
    }
    can_run.can.base_id = static_cast<std::uint32_t>(base);
    can_run.can.kernel_timestamps = !user_rx_timestamps;
    can_run.fifo = fifo;
    can_run.cpu = cpu;
    can_run.duration_s = duration_s;
    can_run.quiet = quiet;
    can_run.stats_json = stats_json;
    can_run.m0_note = m0_note;
    can_run.config_json = "  \"controller\": " + xvert::rt::JsonQuote(ctrl::ToString(kind)) + ",\n" +
                          "  \"gains\": " + xvert::rt::JsonQuote(cfg.gains_path) + ",\n" +
                          "  \"config_hash\": " + xvert::rt::JsonQuote(config_hash) + ",\n" +
                          "  \"kernel_timestamps\": " + (user_rx_timestamps ? "false" : "true") + ",\n" +
                          "  \"proc_delay_us\": " + std::to_string(proc_delay_us) + ",\n" +
                          "  \"proc_jitter_us\": " + std::to_string(proc_jitter_us) + ",\n" +
                          "  \"seed\": " + std::to_string(seed) + ",\n" +
                          "  \"reboot_after\": " + std::to_string(reboot_after) + ",\n" + m0_json;
    return RunOverCan(fc, can_run);
  }

  link::UdpConfig uc;
  uc.bind_address = bind;
  uc.bind_port = port;
  uc.peer_address = server;
  uc.peer_port = 0;
  uc.kernel_timestamps = !user_rx_timestamps;
  std::string err;
  std::unique_ptr<link::UdpTransport> udp = link::UdpTransport::Open(uc, &err);
  if (!udp) {
    std::fprintf(stderr, "xvert_fc_emulator: %s\n", err.c_str());
    return 2;
  }

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  std::string rt_note;
  rt::RealtimeGrant grant;
  if (fifo > 0) {
    rt::RealtimeRequest req;
    req.priority = fifo;
    req.cpu = cpu;
    grant = rt::EnterRealtime(req);
    rt_note = grant.note;
  } else if (cpu >= 0) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0) {
      grant.pinned = true;
      grant.cpu = cpu;
    } else {
      rt_note = "pinning to CPU " + std::to_string(cpu) + " refused";
    }
  }
  if (!rt_note.empty()) std::fprintf(stderr, "xvert_fc_emulator: %s\n", rt_note.c_str());
  if (!quiet) {
    std::printf("xvert_fc_emulator: %s, gains %s (config %s), listening on %s:%u, accepting %s, boot_id 0x%08x, "
                "proc delay %lld us + jitter [0, %lld) us%s, %s%s\n",
                ctrl::ToString(kind), cfg.gains_path.c_str(), config_hash.c_str(), bind.c_str(),
                static_cast<unsigned>(udp->local_port()), server.empty() ? "any source" : server.c_str(), fc.boot_id(),
                static_cast<long long>(proc_delay_us), static_cast<long long>(proc_jitter_us), m0_note,
                grant.fifo ? ("SCHED_FIFO " + std::to_string(grant.priority)).c_str() : "SCHED_OTHER",
                grant.pinned ? (", CPU " + std::to_string(grant.cpu)).c_str() : "");
    std::fflush(stdout);
  }

  SummaryWriter summary;
  static char summary_buffer[8192];  // the JSON lines' stdio buffer, so that no write allocates one
  if (summary_every_s > 0.0 && !summary_jsonl.empty()) {
    summary.jsonl = std::fopen(summary_jsonl.c_str(), "w");
    if (summary.jsonl == nullptr) {
      std::fprintf(stderr, "xvert_fc_emulator: --summary-jsonl '%s': cannot open for writing\n", summary_jsonl.c_str());
      return 2;
    }
    std::setvbuf(summary.jsonl, summary_buffer, _IOFBF, sizeof summary_buffer);
  }
  const auto summary_ns = static_cast<std::int64_t>(summary_every_s * 1e9);

  // ---- The loop: real-time safe from here on.
  const std::int64_t t0 = rt::MonotonicNs();
  summary.t0_ns = summary.last_ns = t0;
  std::int64_t next_summary = t0 + summary_ns;
  const std::int64_t end = duration_s > 0.0 ? t0 + static_cast<std::int64_t>(duration_s * 1e9) : INT64_MAX;
  std::uint8_t buf[kRxCapacity];
  link::UdpTransport::Datagram dg;
  std::uint64_t rejects_seen = 0;
  while (g_stop == 0) {
    const std::int64_t now = rt::MonotonicNs();
    if (now >= end) break;
    if (summary_ns > 0 && now >= next_summary) {
      next_summary = std::max(next_summary + summary_ns, now + 1);
      summary.Write(fc, false);
      fc.ResetWindow();
    }
    const std::int64_t wait_ns = std::min(kPollNs, end - now);
    if (!udp->WaitReadable(summary_ns > 0 ? std::min(wait_ns, std::max<std::int64_t>(next_summary - now, 1)) : wait_ns))
      continue;
    while (udp->Receive(buf, sizeof buf, &dg)) fc.Handle(*udp, buf, dg);
    const std::uint64_t rejects = udp->counters().rejected_source;
    if (rejects != rejects_seen) {
      if (!quiet && rejects_seen == 0) std::fprintf(stderr, "xvert_fc_emulator: %s\n", udp->last_reject().c_str());
      rejects_seen = rejects;
    }
  }
  const double elapsed_s = static_cast<double>(rt::MonotonicNs() - t0) * 1e-9;
  if (grant.fifo) rt::ReturnToNormal();
  if (summary_ns > 0) summary.Write(fc, true);
  if (summary.jsonl != nullptr) std::fclose(summary.jsonl);

  // ---- Reporting.
  const EmulatedFc::Stats& s = fc.stats();
  const link::UdpTransport::Counters c = udp->counters();
  std::string drops;
  for (std::size_t i = 1; i < link::kDecodeErrorCount; ++i) {
    if (s.drops[i] == 0) continue;
    drops += (drops.empty() ? "" : ", ") + ReasonKey(static_cast<link::DecodeError>(i)) + " " + std::to_string(s.drops[i]);
  }
  const rt::LatencySummary p = s.proc_ns.Summary();
  std::printf("xvert_fc_emulator: %llu datagrams, %llu valid, %llu replies, %llu dropped%s%s%s, %llu rejected source, "
              "%llu send failed, proc p50 %.1f us p99 %.1f us max %.1f us, %llu boot(s), %llu run reset(s), %.1f s%s%s\n",
              static_cast<unsigned long long>(s.datagrams), static_cast<unsigned long long>(s.valid),
              static_cast<unsigned long long>(s.replies), static_cast<unsigned long long>(s.drops_total()),
              drops.empty() ? "" : " (", drops.c_str(), drops.empty() ? "" : ")",
              static_cast<unsigned long long>(c.rejected_source), static_cast<unsigned long long>(s.send_failed),
              static_cast<double>(p.p50_ns) * 1e-3, static_cast<double>(p.p99_ns) * 1e-3,
              static_cast<double>(p.max_ns) * 1e-3, static_cast<unsigned long long>(s.boots),
              static_cast<unsigned long long>(s.run_resets), elapsed_s, g_stop != 0 ? " (interrupted)" : "",
              M0AppliedNote(s.m0_ns).c_str());
  std::fflush(stdout);

  if (!stats_json.empty()) {
    std::string config = "  \"controller\": " + xvert::rt::JsonQuote(ctrl::ToString(kind)) + ",\n" +
                         "  \"gains\": " + xvert::rt::JsonQuote(cfg.gains_path) + ",\n" +
                         "  \"vehicle\": " + xvert::rt::JsonQuote(cfg.vehicle_path) + ",\n" +
                         "  \"config_hash\": " + xvert::rt::JsonQuote(config_hash) + ",\n" +
                         "  \"bind\": " + xvert::rt::JsonQuote(bind + ":" + std::to_string(udp->local_port())) + ",\n" +
                         "  \"server\": " + xvert::rt::JsonQuote(server) + ",\n" +
                         "  \"kernel_timestamps\": " + (user_rx_timestamps ? "false" : "true") + ",\n" +
                         "  \"proc_delay_us\": " + std::to_string(proc_delay_us) + ",\n" +
                         "  \"proc_jitter_us\": " + std::to_string(proc_jitter_us) + ",\n" +
                         "  \"seed\": " + std::to_string(seed) + ",\n" +
                         "  \"reboot_after\": " + std::to_string(reboot_after) + ",\n" + m0_json +
                         "  \"sched_fifo\": " + (grant.fifo ? "true" : "false") + ",\n" +
                         "  \"priority\": " + std::to_string(grant.priority) + ",\n" +
                         "  \"cpu\": " + std::to_string(grant.pinned ? grant.cpu : -1) + ",\n" +
                         "  \"memory_locked\": " + (grant.memory_locked ? "true" : "false") + ",\n" +
                         "  \"realtime_note\": " + xvert::rt::JsonQuote(rt_note) + ",\n";
    if (!WriteStatsJson(stats_json, config, fc, c, elapsed_s, g_stop != 0)) {
      std::fprintf(stderr, "xvert_fc_emulator: --stats-json '%s': cannot write\n", stats_json.c_str());
      return 1;
    }
  }
  return 0;
}
