// xvert_listen: subscribes to one rig topic for a while, then prints one
// summary: samples received, first and last sequence number, gaps (missing
// sequence numbers between the first and the last), duplicates, reordered
// samples, rate, and for the stamped topics (frames, commands) the one-way
// latency take-time minus send_mono_ns, in microseconds. That latency is
// CLOCK_MONOTONIC of both ends, so it is valid only with the writer on this
// host.
//
//   xvert_listen --topic frames|commands|state|loop_stats --domain N
//                --partition P --duration S [--no-shm] [--peer IP]...
//                [--expect-count N] [--until-unmatched] [--json]
//
// Exit status: 0; 1 if --expect-count N is given and the count is off by more
// than 1 % of N or any sequence number is missing; 2 if it could not listen
// (bad option, DDS set-up failed).
//
// Used by the simulator node's integration tests (a separate process reading
// the frames) and by scripts/dds_hop_bench.sh.
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "fastdds_log.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/rig/rig_config.hpp"
#include "xvert/rig/security_flags.hpp"
#include "xvert/msg/topics.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/sequence_tracker.hpp"
#include "xvert/rt/stop_signal_watcher.hpp"

namespace {

using namespace xvert;  // in a .cpp only

struct Options {
  std::string topic;
  dds::DdsConfig dds;
  bool no_shm = false;
  double duration_s = 10.0;
  std::optional<std::int64_t> expect_count;
  bool until_unmatched = false;
  int depth = 100;
  int cpu = -1;
  int fifo_priority = 0;
  bool json = false;
  // The command line's, made into dds by ConfigureDds.
  std::vector<std::string> peers;
  std::int64_t expect = -1;  // --expect-count (-1: none)
  bool no_security = false;
  std::string security_dir, rig_path = std::string(XVERT_SOURCE_DIR) + "/config/rig.yaml";
};

// What each topic offers: a run id, a +1 sequence number, a send stamp.
struct Fields {
  std::uint32_t run_id = 0;
  std::optional<std::uint64_t> seq;
  std::optional<std::uint64_t> send_mono_ns;
};
Fields FieldsOf(const msg::SensorFrame& m) { return {m.run_id(), m.seq(), m.send_mono_ns()}; }
Fields FieldsOf(const msg::ActuatorCommand& m) { return {m.run_id(), m.frame_seq(), m.send_mono_ns()}; }
Fields FieldsOf(const msg::VehicleState& m) { return {m.run_id(), m.seq(), std::nullopt}; }
Fields FieldsOf(const msg::LoopStats& m) { return {m.run_id(), std::nullopt, std::nullopt}; }

struct Summary {
  std::int64_t received = 0;
  std::uint32_t runs = 0;
  std::optional<std::uint64_t> first_seq, last_seq;  // of the last run
  std::uint64_t gaps = 0, duplicates = 0, reordered = 0;
  std::uint64_t lost_samples = 0;  // as DDS reports them
  int matched_writers = 0;
  double elapsed_s = 0.0;
  double rate_hz = 0.0;
  bool has_seq = false;
  bool has_latency = false;
  std::vector<std::int64_t> latency_ns;
  bool interrupted = false;
};

// Nearest-rank percentile of sorted values, p in (0, 1].
std::int64_t Percentile(const std::vector<std::int64_t>& sorted, double p) {
  if (sorted.empty()) return 0;
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

// The running account of one topic's samples in a Summary: the count, the
// runs of the writer, the sequence numbers by the project's one accounting
// (xvert/rt/sequence_tracker.hpp: a new run_id starts its own numbering
// unless it carries a soak's seqs on; the last run's first and highest are
// kept), the one-way latency of the stamped topics, the rate between the
// first and the last sample.
class Account {
 public:
  explicit Account(Summary* s) : s_(*s) {}

  void Add(const Fields& f, std::int64_t rx_ns) {
    if (s_.received == 0) first_rx_ns_ = rx_ns;
    last_rx_ns_ = rx_ns;
    ++s_.received;
    if (!run_ || *run_ != f.run_id) {
      run_ = f.run_id;
      ++s_.runs;
    }
    if (f.seq) seq_.Add(f.run_id, *f.seq);
    if (f.send_mono_ns) s_.latency_ns.push_back(rx_ns - static_cast<std::int64_t>(*f.send_mono_ns));
  }

  // After the last sample: the sequence counts, the last run's numbers.
  void CloseRun() {
    if (!seq_.started()) return;
    s_.gaps = seq_.missing();
    s_.duplicates = seq_.duplicates();
    s_.reordered = seq_.reordered();
    s_.first_seq = seq_.first_seq();
    s_.last_seq = seq_.max_seq();
  }

  // Then: the rate, and the latencies sorted.
  void Finish() {
    if (s_.received > 1 && last_rx_ns_ > first_rx_ns_)
      s_.rate_hz = static_cast<double>(s_.received - 1) / (static_cast<double>(last_rx_ns_ - first_rx_ns_) * 1e-9);
    std::sort(s_.latency_ns.begin(), s_.latency_ns.end());
  }

 private:
  Summary& s_;
  rt::SequenceTracker seq_;
  std::optional<std::uint32_t> run_;
  std::int64_t first_rx_ns_ = 0, last_rx_ns_ = 0;
};

template <class T>
int Listen(const Options& o, dds::Participant& participant, Summary* out) {
  std::string err;
  auto reader = participant.MakeReader<T>(dds::MsgTraits<T>::kTopic, dds::MsgTraits<T>::kQos, &err, o.depth);
  if (!reader) {
    std::fprintf(stderr, "xvert_listen: %s\n", err.c_str());
    return 2;
  }
  if (o.fifo_priority > 0) {
    // This thread only; the DDS threads stay as they were created.
    sched_param sp{};
    sp.sched_priority = o.fifo_priority;
    if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0)
      std::fprintf(stderr, "xvert_listen: SCHED_FIFO %d refused; running SCHED_OTHER\n", o.fifo_priority);
  }
  std::atomic<bool> stop{false};
  // Ends the listening loop on SIGINT or SIGTERM, blocked in every thread
  // (Fast DDS's included: blocked before they start) and taken by the
  // watcher's thread, so no handler runs in a DDS or main thread.
  rt::StopSignalWatcher watcher([&] {
    stop.store(true);
    reader->Wake();
  });

  Summary& s = *out;
  T sample;
  Account account(&s);
  bool had_writer = false;
  s.latency_ns.reserve(static_cast<std::size_t>(std::max(0.0, o.duration_s) * 250.0) + 1024);

  const std::int64_t start_ns = rt::MonotonicNs();
  const std::int64_t end_ns = start_ns + static_cast<std::int64_t>(o.duration_s * 1e9);
  const std::int64_t kPollNs = 100'000'000;  // how often the unmatch and the deadline are checked
  for (;;) {
    const std::int64_t now = rt::MonotonicNs();
    if (stop.load() || now >= end_ns) break;
    if (reader->WaitTake(&sample, std::chrono::nanoseconds(std::min(end_ns - now, kPollNs)))) {
      account.Add(FieldsOf(sample), rt::MonotonicNs());
      had_writer = true;  // a sample means a writer, even one that never timed out a wait
      continue;
    }
    const int writers = reader->matched();
    had_writer = had_writer || writers > 0;
    if (o.until_unmatched && had_writer && writers == 0) break;
  }
  while (reader->Take(&sample)) account.Add(FieldsOf(sample), rt::MonotonicNs());  // what arrived before the end

  s.interrupted = stop.load();
  s.has_seq = FieldsOf(sample).seq.has_value();
  s.has_latency = FieldsOf(sample).send_mono_ns.has_value();
  account.CloseRun();
  s.lost_samples = reader->LostSamples();
  s.matched_writers = reader->matched();
  s.elapsed_s = static_cast<double>(rt::MonotonicNs() - start_ns) * 1e-9;
  account.Finish();
  return 0;
}

std::string OptU64(const std::optional<std::uint64_t>& v) {
  return v ? std::to_string(*v) : std::string("null");
}

void Print(const Options& o, const Summary& s, bool pass) {
  const auto& lat = s.latency_ns;
  const double p50 = static_cast<double>(Percentile(lat, 0.50)) * 1e-3;
  const double p99 = static_cast<double>(Percentile(lat, 0.99)) * 1e-3;
  const double max = lat.empty() ? 0.0 : static_cast<double>(lat.back()) * 1e-3;
  const std::string dds_topic(o.topic == "frames"     ? msg::topic::kSensorFrame
                              : o.topic == "commands" ? msg::topic::kActuatorCommand
                              : o.topic == "state"    ? msg::topic::kVehicleState
                                                      : msg::topic::kLoopStats);
  if (o.json) {
    std::printf(
        "{\"topic\": \"%s\", \"dds_topic\": \"%s\", \"domain\": %d, \"partition\": \"%s\", \"shared_memory\": %s, "
        "\"cpu\": %d, \"fifo_priority\": %d, \"reader_depth\": %d, \"duration_s\": %.3f, \"elapsed_s\": %.3f, "
        "\"interrupted\": %s, \"received\": %" PRId64 ", \"runs\": %u, \"first_seq\": %s, \"last_seq\": %s, "
        "\"gaps\": %s, \"duplicates\": %s, \"reordered\": %s, \"lost_samples\": %" PRIu64
        ", \"matched_writers\": %d, \"rate_hz\": %.3f",
        o.topic.c_str(), dds_topic.c_str(), o.dds.domain_id, o.dds.partition.c_str(),
        o.dds.shared_memory ? "true" : "false", o.cpu, o.fifo_priority, o.depth, o.duration_s, s.elapsed_s,
        s.interrupted ? "true" : "false", s.received, s.runs, OptU64(s.first_seq).c_str(),
        OptU64(s.last_seq).c_str(), s.has_seq ? std::to_string(s.gaps).c_str() : "null",
        s.has_seq ? std::to_string(s.duplicates).c_str() : "null",
        s.has_seq ? std::to_string(s.reordered).c_str() : "null", s.lost_samples, s.matched_writers, s.rate_hz);
    if (s.has_latency && !lat.empty()) {
      std::printf(", \"latency_us\": {\"count\": %zu, \"min\": %.1f, \"p50\": %.1f, \"p99\": %.1f, \"max\": %.1f}",
                  lat.size(), static_cast<double>(lat.front()) * 1e-3, p50, p99, max);
    } else {
      std::printf(", \"latency_us\": null");
    }
    if (o.expect_count) std::printf(", \"expect_count\": %" PRId64, *o.expect_count);
    std::printf(", \"pass\": %s}\n", pass ? "true" : "false");
    return;
  }
  std::printf("xvert_listen %s (%s, domain %d, partition %s, %s): %" PRId64 " samples in %.2f s, %.1f Hz",
              o.topic.c_str(), dds_topic.c_str(), o.dds.domain_id, o.dds.partition.c_str(),
              o.dds.shared_memory ? "shm+udp" : "udp only", s.received, s.elapsed_s, s.rate_hz);
  if (s.has_seq) {
    std::printf(", seq %s..%s, gaps %" PRIu64 ", duplicates %" PRIu64 ", reordered %" PRIu64,
                OptU64(s.first_seq).c_str(), OptU64(s.last_seq).c_str(), s.gaps, s.duplicates, s.reordered);
  }
  std::printf(", runs %u, DDS lost %" PRIu64 ", writers %d%s", s.runs, s.lost_samples, s.matched_writers,
              s.interrupted ? ", interrupted" : "");
  if (s.has_latency && !lat.empty())
    std::printf("; one-way latency [us] p50 %.1f p99 %.1f max %.1f (same-host CLOCK_MONOTONIC)", p50, p99, max);
  if (o.expect_count) std::printf("; expected %" PRId64 ": %s", *o.expect_count, pass ? "PASS" : "FAIL");
  std::printf("\n");
}

void DeclareOptions(CLI::App& app, Options* o) {
  app.add_option("--topic", o->topic, "frames | commands | state | loop_stats")
      ->required()
      ->check(CLI::IsMember({"frames", "commands", "state", "loop_stats"}));
  app.add_option("--domain", o->dds.domain_id, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--partition", o->dds.partition, "DDS partition (one per rig)");
  app.add_option("--qos", o->dds.qos_file, "Fast DDS XML profiles (config/dds/xvert_qos.xml); default: built-in");
  app.add_flag("--no-shm", o->no_shm, "UDPv4 only: no shared memory, no data sharing");
  app.add_option("--rig", o->rig_path, "the rig file, for its DDS Security settings only");
  xvert::rig::AddSecurityFlags(app, &o->no_security, &o->security_dir);
  app.add_option("--peer", o->peers, "unicast discovery peer, ip or ip:port (repeatable)");
  app.add_option("--duration", o->duration_s, "how long to listen [s]")->check(CLI::PositiveNumber);
  app.add_option("--expect-count", o->expect, "exit 1 if the count is off by > 1 % or a sequence number is missing")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--until-unmatched", o->until_unmatched, "stop early once every writer seen has left");
  app.add_option("--depth", o->depth, "reader history depth (KEEP_LAST)")->check(CLI::Range(1, 100000));
  app.add_option("--cpu", o->cpu, "pin the process (its DDS threads too) to this CPU; -1: not pinned")
      ->check(CLI::Range(-1, 1023));
  app.add_option("--fifo", o->fifo_priority, "SCHED_FIFO priority of the taking thread; 0: SCHED_OTHER")
      ->check(CLI::Range(0, 99));
  app.add_flag("--json", o->json, "one JSON object on stdout");
}

// The participant's settings from the options and the rig's DDS Security;
// false, the reason printed, when the partition or the rig is refused.
bool ConfigureDds(Options* o) {
  if (const std::string why = dds::PartitionError(o->dds.partition); !why.empty()) {
    std::fprintf(stderr, "xvert_listen: --partition: %s\n", why.c_str());
    return false;
  }
  o->dds.shared_memory = !o->no_shm;
  if (o->expect >= 0) o->expect_count = o->expect;
  o->dds.initial_peers = o->peers;
  o->dds.participant_name = "xvert_listen";
  try {
    rig::DdsOverrides so;
    so.no_security = o->no_security;
    so.security_dir = o->security_dir;
    so.security_role = "monitor";
    rig::ApplyRigSecurity(rig::LoadRig(o->rig_path), so, &o->dds);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xvert_listen: %s\n", e.what());
    return false;
  }
  return true;
}

// --topic's listening: 0, or 2 when the reader cannot be made.
int ListenToTopic(const Options& o, dds::Participant& participant, Summary* s) {
  int rc = 2;
  if (o.topic == "frames") rc = Listen<msg::SensorFrame>(o, participant, s);
  if (o.topic == "commands") rc = Listen<msg::ActuatorCommand>(o, participant, s);
  if (o.topic == "state") rc = Listen<msg::VehicleState>(o, participant, s);
  if (o.topic == "loop_stats") rc = Listen<msg::LoopStats>(o, participant, s);
  return rc;
}

// --cpu: the process (its DDS threads too, created after) on one CPU; false,
// the reason printed, when refused.
bool PinProcess(int cpu) {
  if (cpu < 0) return true;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0) {
    std::fprintf(stderr, "xvert_listen: cannot pin to CPU %d\n", cpu);
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Subscribe to one xvert topic and print one summary (count, gaps, rate, latency)"};
  DeclareOptions(app, &o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!ConfigureDds(&o)) return 2;

  xvert::hil::observer::FastDdsLogToStderr();
  if (!PinProcess(o.cpu)) return 2;
  rt::BlockStopSignals();

  std::string err;
  auto participant = dds::Participant::Create(o.dds, &err);
  if (!participant) {
    std::fprintf(stderr, "xvert_listen: %s\n", err.c_str());
    return 2;
  }
  Summary s;
  if (const int rc = ListenToTopic(o, *participant, &s); rc != 0) return rc;
  bool pass = true;
  if (o.expect_count) {
    const double n = static_cast<double>(*o.expect_count);
    pass = std::fabs(static_cast<double>(s.received) - n) <= 0.01 * n && s.gaps == 0;
  }
  Print(o, s, pass);
  std::fflush(stdout);
  return pass ? 0 : 1;
}
