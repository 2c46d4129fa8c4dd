// xvert_dds_ping: the publishing half of the DDS hop benchmark
// (scripts/dds_hop_bench.sh). Writes SensorFrame at a fixed rate, on an
// absolute CLOCK_MONOTONIC schedule, stamping send_mono_ns just before each
// Write; xvert_listen, in another process, takes them and reports take time
// minus send_mono_ns. Waits for a reader before the first frame, so the
// count the listener expects is exact: rate * duration frames, seq 0..N-1.
//
//   xvert_dds_ping --domain 0 --partition xvert --rate 200 --duration 10 [--no-shm] [--json]
//
// Prints on stdout how many frames went out, how many Write calls failed, how
// long Write took (p50, p99, max) and how late the sends were against their
// schedule. Exit status: 0; 1 if no reader matched or a Write failed; 2 on a
// set-up error.
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "xvert/dds/participant.hpp"
#include "xvert/rig/rig_config.hpp"
#include "xvert/rig/security_flags.hpp"
#include "xvert/msg/topics.hpp"

namespace {

using namespace xvert;  // in a .cpp only

constexpr std::int64_t kNsPerS = 1'000'000'000;

std::int64_t MonoNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

void SleepUntil(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(t_ns % kNsPerS);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::int64_t Percentile(const std::vector<std::int64_t>& sorted, double p) {
  if (sorted.empty()) return 0;
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

// A plausible frame: the vehicle at rest, nose up (hover attitude).
msg::SensorFrame HoverFrame(std::uint32_t run_id) {
  msg::SensorFrame f;
  f.run_id(run_id);
  f.acc_mps2({9.81f, 0.0f, 0.0f});
  f.gyr_radps({0.0f, 0.0f, 0.0f});
  f.sonar_m(0.2f);
  f.sonar_timeout(false);
  f.u_ref_mps(0.0f);
  f.w_ref_radps({0.0f, 0.0f, 0.0f});
  f.pd_ref_m(-1.0f);
  f.q_ref({0.70710678f, 0.0f, 0.70710678f, 0.0f});
  return f;
}

struct Options {
  dds::DdsConfig cfg;
  bool no_shm = false, json = false;
  std::vector<std::string> peers;
  double rate_hz = 200.0, duration_s = 10.0, wait_match_s = 10.0;
  int settle_ms = 300, linger_ms = 500, cpu = -1, fifo = 0;
  bool no_security = false;
  std::string security_dir, rig_path = std::string(XVERT_SOURCE_DIR) + "/config/rig.yaml";
};

void DeclareOptions(CLI::App& app, Options* o) {
  app.add_option("--domain", o->cfg.domain_id, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--partition", o->cfg.partition, "DDS partition");
  app.add_option("--qos", o->cfg.qos_file, "Fast DDS XML profiles; default: built-in");
  app.add_flag("--no-shm", o->no_shm, "UDPv4 only: no shared memory, no data sharing");
  app.add_option("--rig", o->rig_path, "the rig file, for its DDS Security settings only");
  xvert::rig::AddSecurityFlags(app, &o->no_security, &o->security_dir);
  app.add_option("--peer", o->peers, "unicast discovery peer, ip or ip:port (repeatable)");
  app.add_option("--rate", o->rate_hz, "frames per second")->check(CLI::Range(0.1, 100000.0));
  app.add_option("--duration", o->duration_s, "seconds of frames (rate * duration frames)")->check(CLI::PositiveNumber);
  app.add_option("--wait-match", o->wait_match_s, "how long to wait for a reader [s]")->check(CLI::PositiveNumber);
  app.add_option("--settle-ms", o->settle_ms, "pause after the match, for the reader to match back [ms]")
      ->check(CLI::Range(0, 60000));
  app.add_option("--linger-ms", o->linger_ms, "pause after the last frame before leaving [ms]")->check(CLI::Range(0, 60000));
  app.add_option("--cpu", o->cpu, "pin the process (its DDS threads too) to this CPU; -1: not pinned")
      ->check(CLI::Range(-1, 1023));
  app.add_option("--fifo", o->fifo, "SCHED_FIFO priority of the writing thread; 0: SCHED_OTHER")->check(CLI::Range(0, 99));
  app.add_flag("--json", o->json, "one JSON object on stdout");
}

// The DDS settings from the flags and the rig's security. False after
// saying why.
bool Configure(Options* o) {
  if (const std::string why = dds::PartitionError(o->cfg.partition); !why.empty()) {
    std::fprintf(stderr, "xvert_dds_ping: --partition: %s\n", why.c_str());
    return false;
  }
  o->cfg.shared_memory = !o->no_shm;
  try {
    rig::DdsOverrides so;
    so.no_security = o->no_security;
    so.security_dir = o->security_dir;
    so.security_role = "simulator";
    rig::ApplyRigSecurity(rig::LoadRig(o->rig_path), so, &o->cfg);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xvert_dds_ping: %s\n", e.what());
    return false;
  }
  o->cfg.initial_peers = o->peers;
  return true;
}

// Fast DDS logs to stdout by default; stdout is for the summary.
void LogToStderr() {
  namespace fl = eprosima::fastdds::dds;
  fl::Log::ClearConsumers();
  auto to_stderr = std::make_unique<fl::StdoutErrConsumer>();
  to_stderr->stderr_threshold(fl::Log::Kind::Info);
  fl::Log::RegisterConsumer(std::move(to_stderr));
}

// What went out: rate * duration frames, each Write's duration and how late
// it was sent against its schedule.
struct Sent {
  std::int64_t n = 0, failed = 0;
  std::vector<std::int64_t> write_ns, late_ns;
};

// The frames on an absolute schedule, the first a period from now.
Sent Publish(dds::Writer<msg::SensorFrame>& writer, const Options& o) {
  Sent s;
  s.n = static_cast<std::int64_t>(std::llround(o.rate_hz * o.duration_s));
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / o.rate_hz));
  s.write_ns.reserve(static_cast<std::size_t>(s.n));
  s.late_ns.reserve(static_cast<std::size_t>(s.n));
  msg::SensorFrame f = HoverFrame(std::random_device{}());
  const std::int64_t t0 = MonoNs() + period_ns;
  for (std::int64_t k = 0; k < s.n; ++k) {
    const std::int64_t due = t0 + k * period_ns;
    SleepUntil(due);
    f.seq(static_cast<std::uint64_t>(k));
    f.sim_time_s(static_cast<double>(k) / o.rate_hz);
    const std::int64_t before = MonoNs();
    f.send_mono_ns(static_cast<std::uint64_t>(before));
    if (!writer.Write(f)) ++s.failed;
    s.write_ns.push_back(MonoNs() - before);
    s.late_ns.push_back(before - due);
  }
  return s;
}

void PrintSummary(const Options& o, Sent* s, int readers) {
  std::vector<std::int64_t>& write_ns = s->write_ns;
  std::vector<std::int64_t>& late_ns = s->late_ns;
  std::sort(write_ns.begin(), write_ns.end());
  std::sort(late_ns.begin(), late_ns.end());
  auto us = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  if (o.json) {
    std::printf(
        "{\"sent\": %" PRId64 ", \"failed\": %" PRId64 ", \"rate_hz\": %.3f, \"shared_memory\": %s, \"cpu\": %d, "
        "\"fifo_priority\": %d, \"readers_at_end\": %d, \"write_us\": {\"p50\": %.1f, \"p99\": %.1f, \"max\": %.1f}, "
        "\"send_late_us\": {\"p50\": %.1f, \"p99\": %.1f, \"max\": %.1f}}\n",
        s->n, s->failed, o.rate_hz, o.cfg.shared_memory ? "true" : "false", o.cpu, o.fifo, readers,
        us(Percentile(write_ns, 0.5)), us(Percentile(write_ns, 0.99)), us(write_ns.empty() ? 0 : write_ns.back()),
        us(Percentile(late_ns, 0.5)), us(Percentile(late_ns, 0.99)), us(late_ns.empty() ? 0 : late_ns.back()));
  } else {
    std::printf(
        "xvert_dds_ping: %" PRId64 " frames at %.1f Hz (%s), %" PRId64 " failed writes, %d readers at the end; "
        "Write [us] p50 %.1f p99 %.1f max %.1f; send lateness [us] p50 %.1f p99 %.1f max %.1f\n",
        s->n, o.rate_hz, o.cfg.shared_memory ? "shm+udp" : "udp only", s->failed, readers,
        us(Percentile(write_ns, 0.5)), us(Percentile(write_ns, 0.99)), us(write_ns.empty() ? 0 : write_ns.back()),
        us(Percentile(late_ns, 0.5)), us(Percentile(late_ns, 0.99)), us(late_ns.empty() ? 0 : late_ns.back()));
  }
  std::fflush(stdout);
}

// The benchmark's run, once the options hold: the exit status (the file
// comment).
int Run(const Options& o) {
  LogToStderr();
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) {
      std::fprintf(stderr, "xvert_dds_ping: cannot pin to CPU %d\n", o.cpu);
      return 2;
    }
  }
  std::string err;
  auto participant = dds::Participant::Create(o.cfg, &err);
  auto writer = participant ? participant->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame,
                                                                         dds::Qos::kPeriodic, &err)
                            : nullptr;
  if (!writer) {
    std::fprintf(stderr, "xvert_dds_ping: %s\n", err.c_str());
    return 2;
  }
  if (o.fifo > 0) {
    sched_param sp{};
    sp.sched_priority = o.fifo;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0)
      std::fprintf(stderr, "xvert_dds_ping: SCHED_FIFO %d refused; running SCHED_OTHER\n", o.fifo);
  }
  if (!writer->WaitForMatch(1, std::chrono::milliseconds(static_cast<std::int64_t>(o.wait_match_s * 1e3)))) {
    std::fprintf(stderr, "xvert_dds_ping: no reader on %s (domain %d, partition %s) within %.1f s\n",
                 std::string(msg::topic::kSensorFrame).c_str(), o.cfg.domain_id, o.cfg.partition.c_str(),
                 o.wait_match_s);
    return 1;
  }
  // Matching is two-sided: a best-effort reader drops data from a writer it
  // has not matched yet.
  std::this_thread::sleep_for(std::chrono::milliseconds(o.settle_ms));
  Sent s = Publish(*writer, o);
  const int readers = writer->matched();
  std::this_thread::sleep_for(std::chrono::milliseconds(o.linger_ms));
  PrintSummary(o, &s, readers);
  return s.failed == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  o.cfg.participant_name = "xvert_dds_ping";
  CLI::App app{"Publish SensorFrame at a fixed rate, stamped for one-way latency (DDS hop benchmark)"};
  DeclareOptions(app, &o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!Configure(&o)) return 2;
  return Run(o);
}
