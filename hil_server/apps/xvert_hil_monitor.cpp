// xvert_hil_monitor: watches a running rig from nothing but its DDS domain
// and partition. Subscribes to the six rig topics, and once a second shows
// the frame and command rates (its own receipt counts), the FC link's
// counts, RTT percentiles and jitter (LinkStats), the simulator loop's
// overruns and wake-up latency (LoopStats), the attitude error against the
// reference, and who is connected: the DDS participants discovered in the
// partition with the topics they write and read, and a verdict per source
// (simulator, HIL server, FC). The verdicts are re-evaluated every 100 ms;
// when the simulator or the FC goes silent or comes back, a report is
// printed at once (and the once-a-second rhythm restarts from it), so an FC
// that stops answering shows within fc_silent_ms + 0.1 s.
//
// --all watches every rig of the domain instead of one partition: a lab of
// rigs shares one DDS domain, one partition per rig. The partitions come
// from DDS's own discovery data (each writer and reader announces its
// partitions), a partition is a rig's when the rig's own processes write in
// it (hil::IdentifyRig), and its name is the one they announce in their
// participant's USER_DATA (config/rig.yaml `name`, or --rig-name). Each rig
// found gets readers of its own in its partition; the page is one line per
// rig (rate, steps, RTT p99, replies lost, loop overruns, FC verdict), --json
// one object per rig per second, as for one rig, with its "rig" name.
//
//   xvert_hil_monitor [--rig config/rig.yaml] [--domain N] [--partition P | --all]
//                     [--json] [--record DIR] [--duration S] [--no-shm] [--peer IP]...
//                     [--record-mcap FILE [--mcap-max-mb M] [--mcap-max-s S] [--latency-log CSV]]
//
// Output: a terminal block per second (the screen is cleared first when
// stdout is a terminal), or with --json one JSON object per line: "event"
// "tick" (once a second), "change" (a verdict changed) or "final" (at exit).
// --record DIR writes DIR/<topic>.csv for the six topics, one row per
// sample with every field, written by a thread of its own through a bounded
// queue (rows that do not fit are counted, never block the reader); the
// files are flushed and closed at exit. --record-mcap FILE writes every
// sample of every topic to an MCAP file (hil/mcap_recorder.hpp; README,
// "MCAP recording"), with hil_server's latency log (--latency-log, followed
// as the server writes it) as a JSON channel; --mcap-max-mb / --mcap-max-s
// rotate it.
//
// Exit status: 0; 2 on a bad option or a DDS set-up failure; 1 if a
// recorder (CSV or MCAP) lost rows or could not write.
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cinttypes>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "xvert/dds/participant.hpp"
#include "xvert/hil/mcap_recorder.hpp"
#include "xvert/hil/monitor.hpp"
#include "xvert/hil/monitor_csv.hpp"
#include "xvert/msg/topics.hpp"
#include "xvert/rig/rig_config.hpp"
#include "xvert/rig/security_flags.hpp"
#include "xvert/rt/stop_signal.hpp"

namespace {

using namespace xvert;  // in a .cpp only

constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kPollNs = 10'000'000;      // readers drained every 10 ms
constexpr std::int64_t kCheckNs = 100'000'000;    // verdicts re-evaluated every 100 ms
constexpr std::int64_t kReportNs = kNsPerS;       // one report a second
// Reader depth of the 200 Hz topics: 1.28 s of samples, far more than the
// 10 ms between drains, so that the monitor's own delays cost no sample.
constexpr int kPeriodicDepth = 256;
// Record mode: batches (one per topic per drain) waiting for the writer
// thread; 6000 is about 10 s of backlog (a stalled disk), then rows drop.
constexpr std::size_t kMaxQueuedBatches = 6000;

std::int64_t MonoNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

void SleepNs(std::int64_t ns) {
  const timespec ts{static_cast<time_t>(ns / kNsPerS), static_cast<long>(ns % kNsPerS)};
  nanosleep(&ts, nullptr);
}

// Writes the CSV files of --record on its own thread.
class Recorder {
 public:
  ~Recorder() { Close(); }

  bool Open(const std::string& dir, std::string* error) {
    for (std::size_t i = 0; i < hil::kMonTopics; ++i) {
      const auto t = static_cast<hil::MonTopic>(i);
      const std::string path = dir + "/" + hil::TopicName(t) + ".csv";
      files_[i] = std::fopen(path.c_str(), "w");
      if (!files_[i]) {
        *error = path + ": cannot open for writing";
        return false;
      }
      std::fprintf(files_[i], "%s\n", hil::CsvHeader(t).c_str());
    }
    thread_ = std::thread([this] { Run(); });
    return true;
  }

  // Hands one batch of rows over; never blocks on the disk.
  void Push(hil::MonTopic t, std::string rows, std::uint64_t n_rows) {
    if (rows.empty()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.size() >= kMaxQueuedBatches) {
        dropped_rows_ += n_rows;
        return;
      }
      queue_.push_back({t, std::move(rows), n_rows});
    }
    cv_.notify_one();
  }

  // Writes what is queued, flushes and closes the files.
  void Close() {
    if (thread_.joinable()) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        done_ = true;
      }
      cv_.notify_one();
      thread_.join();
    }
    for (std::FILE*& f : files_) {
      if (!f) continue;
      if (std::fclose(f) != 0) write_failed_ = true;
      f = nullptr;
    }
  }

  std::uint64_t rows() const { return rows_; }
  std::uint64_t dropped_rows() const { return dropped_rows_; }
  bool write_failed() const { return write_failed_; }

 private:
  struct Batch {
    hil::MonTopic topic;
    std::string rows;
    std::uint64_t n_rows;
  };
  void Run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      cv_.wait(lock, [this] { return done_ || !queue_.empty(); });
      if (queue_.empty() && done_) return;
      Batch b = std::move(queue_.front());
      queue_.pop_front();
      lock.unlock();
      std::FILE* f = files_[static_cast<std::size_t>(b.topic)];
      if (std::fwrite(b.rows.data(), 1, b.rows.size(), f) != b.rows.size()) write_failed_ = true;
      rows_ += b.n_rows;
      lock.lock();
    }
  }

  std::array<std::FILE*, hil::kMonTopics> files_{};
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Batch> queue_;
  bool done_ = false;
  std::atomic<std::uint64_t> rows_{0}, dropped_rows_{0};
  std::atomic<bool> write_failed_{false};
};

// The six readers of one rig, drained into its aggregator (and the recorder).
struct Readers {
  std::unique_ptr<dds::Reader<msg::SensorFrame>> frames;
  std::unique_ptr<dds::Reader<msg::ActuatorCommand>> commands;
  std::unique_ptr<dds::Reader<msg::VehicleState>> states;
  std::unique_ptr<dds::Reader<msg::FcTelemetry>> telemetry;
  std::unique_ptr<dds::Reader<msg::LoopStats>> loop_stats;
  std::unique_ptr<dds::Reader<msg::LinkStats>> link_stats;

  std::array<int, hil::kMonTopics> Matched() const {
    return {frames->matched(),    commands->matched(),   states->matched(),
            telemetry->matched(), loop_stats->matched(), link_stats->matched()};
  }
};

template <class T>
std::unique_ptr<dds::Reader<T>> MakeReader(dds::Participant& p, int depth, const std::string& partition,
                                           std::string* err) {
  return p.MakeReader<T>(dds::MsgTraits<T>::kTopic, dds::MsgTraits<T>::kQos, err, depth, partition);
}

// The six readers in `partition` (the participant's own when empty).
bool MakeReaders(dds::Participant& p, const std::string& partition, Readers* r, std::string* err) {
  r->frames = MakeReader<msg::SensorFrame>(p, kPeriodicDepth, partition, err);
  if (r->frames) r->commands = MakeReader<msg::ActuatorCommand>(p, kPeriodicDepth, partition, err);
  if (r->commands) r->states = MakeReader<msg::VehicleState>(p, kPeriodicDepth, partition, err);
  if (r->states) r->telemetry = MakeReader<msg::FcTelemetry>(p, kPeriodicDepth, partition, err);
  if (r->telemetry) r->loop_stats = MakeReader<msg::LoopStats>(p, 0, partition, err);
  if (r->loop_stats) r->link_stats = MakeReader<msg::LinkStats>(p, 0, partition, err);
  return r->link_stats != nullptr;
}

std::vector<hil::PeerInfo> Peers(const dds::Participant& p, const std::string& partition) {
  std::vector<hil::PeerInfo> out;
  for (const dds::DiscoveredParticipant& d : p.Discovered(partition))
    out.push_back({d.name, d.guid_prefix, d.rig, d.writes, d.reads});
  return out;
}

// One rig watched: its partition and name, its readers, its figures.
struct RigWatch {
  hil::MonitorContext ctx;
  Readers readers;
  hil::MonitorAggregator agg;
  hil::SourceVerdict sim_v, fc_v;
  RigWatch(const hil::MonitorConfig& c, std::int64_t start_ns) : agg(c, start_ns) {}
};

hil::McapRecorder* g_mcap = nullptr;  // --record-mcap

template <class T, class OnSample>
void Drain(dds::Reader<T>& r, hil::MonTopic topic, Recorder* rec, OnSample on_sample) {
  T m;
  dds::SampleMeta meta;
  std::string rows;
  std::uint64_t n = 0;
  while (r.Take(&m, &meta)) {
    const std::int64_t rx = MonoNs();
    on_sample(m, rx);
    if (g_mcap) g_mcap->Push(topic, m, meta, rx);
    if (rec) {
      hil::AppendCsvRow(m, rx, &rows);
      ++n;
    }
  }
  if (rec) rec->Push(topic, std::move(rows), n);
}

void DrainAll(Readers& r, hil::MonitorAggregator& agg, Recorder* rec) {
  using hil::MonTopic;
  Drain(*r.frames, MonTopic::kSensorFrame, rec, [&](const auto& m, std::int64_t t) { agg.OnFrame(m, t); });
  Drain(*r.commands, MonTopic::kActuatorCommand, rec, [&](const auto& m, std::int64_t t) { agg.OnCommand(m, t); });
  Drain(*r.states, MonTopic::kVehicleState, rec, [&](const auto& m, std::int64_t t) { agg.OnState(m, t); });
  Drain(*r.telemetry, MonTopic::kFcTelemetry, rec, [&](const auto& m, std::int64_t t) { agg.OnTelemetry(m, t); });
  Drain(*r.loop_stats, MonTopic::kLoopStats, rec, [&](const auto& m, std::int64_t t) { agg.OnLoopStats(m, t); });
  Drain(*r.link_stats, MonTopic::kLinkStats, rec, [&](const auto& m, std::int64_t t) { agg.OnLinkStats(m, t); });
}

// A verdict change worth an early report: a source going silent or coming back.
bool SilenceChanged(const hil::SourceVerdict& before, const hil::SourceVerdict& now) {
  return (before.state == hil::Liveness::kSilent) != (now.state == hil::Liveness::kSilent);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Monitor a running xvert rig from its DDS topics (rates, link, loop, attitude, who is connected)"};
  std::string rig_path = std::string(XVERT_SOURCE_DIR) + "/config/rig.yaml";
  std::string partition, record_dir, qos, mcap_path, latency_log;
  int domain = -1;
  bool json = false, no_shm = false, all = false;
  double mcap_max_mb = 0.0, mcap_max_s = 0.0;
  double duration_s = 0.0, fc_silent_ms = 250.0;
  std::vector<std::string> peers;
  app.add_option("--rig", rig_path, "rig settings: the default domain, partition, QoS file, transports");
  app.add_option("--domain", domain, "override the rig's DDS domain")->check(CLI::Range(0, 232));
  app.add_option("--partition", partition, "override the rig's DDS partition");
  app.add_flag("--all", all, "every rig of the domain (found through DDS discovery), one line (or JSON object) per rig");
  app.add_option("--qos", qos, "Fast DDS XML profiles (default: the rig's)");
  app.add_flag("--json", json, "one JSON object per line, once a second (and at once when a verdict changes)");
  app.add_option("--record", record_dir, "write every sample of every topic to DIR/<topic>.csv (DIR must exist)");
  app.add_option("--record-mcap", mcap_path, "write every sample of every topic to an MCAP file");
  app.add_option("--mcap-max-mb", mcap_max_mb, "rotate the MCAP file at this size [MiB] (0: never): FILE_000.mcap, ...")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--mcap-max-s", mcap_max_s, "rotate the MCAP file at this age [s] (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--latency-log", latency_log, "hil_server's --latency-log CSV: followed into the MCAP file");
  app.add_option("--duration", duration_s, "stop after S seconds (0: until SIGINT or SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-shm", no_shm, "UDPv4 only for DDS (no shared memory, no data sharing)");
  bool no_security = false;
  std::string security_dir;
  xvert::rig::AddSecurityFlags(app, &no_security, &security_dir);
  app.add_option("--peer", peers, "DDS unicast discovery peer, ip or ip:port (repeatable)");
  app.add_option("--fc-silent-ms", fc_silent_ms, "the FC is not answering after this long without a reply")
      ->check(CLI::Range(10.0, 10000.0));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  dds::DdsConfig cfg;
  try {
    // The rig's DDS settings, each overridden by its flag when given; an
    // explicit --partition, even an empty one, is taken as given (and
    // refused below when it is not a plain name).
    const rig::DdsOverrides flags{
        .domain_id = domain, .partition = partition, .qos_file = qos, .no_shm = no_shm, .initial_peers = peers, .rig_name = {},
        .no_security = no_security, .security_dir = security_dir, .security_role = "monitor"};
    rig::ApplyRigDds(rig::LoadRig(rig_path), flags, &cfg);
    if (app.count("--partition") > 0) cfg.partition = partition;
    if (const std::string why = dds::PartitionError(cfg.partition); !why.empty())
      throw std::runtime_error((app.count("--partition") > 0 ? std::string("--partition") : rig_path) + ": " + why);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xvert_hil_monitor: %s\n", e.what());
    return 2;
  }
  cfg.participant_name = std::string(dds::role::kMonitor);
  cfg.track_discovery = true;
  cfg.rig_name.clear();  // an observer: it announces no rig
  if (all && (!record_dir.empty() || !mcap_path.empty())) {
    std::fprintf(stderr, "xvert_hil_monitor: --all shows the rigs; record one rig at a time (--partition P --record...)\n");
    return 2;
  }
  hil::MonitorConfig mcfg;
  mcfg.fc_silent_after_ns = static_cast<std::int64_t>(fc_silent_ms * 1e6);
  mcfg.stream_silent_after_ns = std::max(mcfg.stream_silent_after_ns, mcfg.fc_silent_after_ns);
  std::string err;
  if (!mcfg.Validate(&err)) {
    std::fprintf(stderr, "xvert_hil_monitor: %s\n", err.c_str());
    return 2;
  }

  // Fast DDS logs to stdout by default; stdout is for the reports.
  {
    namespace fl = eprosima::fastdds::dds;
    fl::Log::ClearConsumers();
    auto to_stderr = std::make_unique<fl::StdoutErrConsumer>();
    to_stderr->stderr_threshold(fl::Log::Kind::Info);
    fl::Log::RegisterConsumer(std::move(to_stderr));
  }
  const std::atomic<bool>& stop = rt::InstallStopSignalHandlers();

  std::unique_ptr<Recorder> recorder;
  if (!record_dir.empty()) {
    recorder = std::make_unique<Recorder>();
    if (!recorder->Open(record_dir, &err)) {
      std::fprintf(stderr, "xvert_hil_monitor: --record: %s\n", err.c_str());
      return 2;
    }
  }

  std::unique_ptr<hil::McapRecorder> mcap;
  if (!mcap_path.empty()) {
    hil::McapRecorder::Options mo;
    mo.path = mcap_path;
    mo.max_bytes = static_cast<std::uint64_t>(mcap_max_mb * 1024.0 * 1024.0);
    mo.max_s = mcap_max_s;
    mo.latency_log_path = latency_log;
    mo.domain_id = cfg.domain_id;
    mo.partition = cfg.partition;
    mcap = std::make_unique<hil::McapRecorder>();
    if (!mcap->Open(mo, &err)) {
      std::fprintf(stderr, "xvert_hil_monitor: --record-mcap: %s\n", err.c_str());
      return 2;
    }
    g_mcap = mcap.get();
  } else if (!latency_log.empty() || mcap_max_mb > 0.0 || mcap_max_s > 0.0) {
    std::fprintf(stderr, "xvert_hil_monitor: --latency-log, --mcap-max-mb and --mcap-max-s need --record-mcap\n");
    return 2;
  }

  auto participant = dds::Participant::Create(cfg, &err);
  if (!participant) {
    std::fprintf(stderr, "xvert_hil_monitor: %s\n", err.c_str());
    return 2;
  }
  const bool tty = isatty(STDOUT_FILENO) == 1;
  const std::int64_t start = MonoNs();
  const std::int64_t end = duration_s > 0.0 ? start + static_cast<std::int64_t>(duration_s * 1e9) : INT64_MAX;
  // One rig (its partition), or with --all every rig found so far.
  std::vector<std::unique_ptr<RigWatch>> rigs;
  if (!all) {
    auto w = std::make_unique<RigWatch>(mcfg, start);
    w->ctx.domain_id = cfg.domain_id;
    w->ctx.partition = cfg.partition;
    if (!MakeReaders(*participant, "", &w->readers, &err)) {
      std::fprintf(stderr, "xvert_hil_monitor: %s\n", err.c_str());
      return 2;
    }
    rigs.push_back(std::move(w));
  }
  // --all: the partitions DDS discovery has named, each a rig's once the
  // rig's own processes write in it; readers of its own for each new one.
  auto discover = [&](std::int64_t now) {
    for (const std::string& p : participant->DiscoveredPartitions()) {
      if (!dds::PartitionError(p).empty()) continue;  // one we cannot join (a wildcard, the default one)
      if (std::any_of(rigs.begin(), rigs.end(), [&](const auto& w) { return w->ctx.partition == p; })) continue;
      const hil::RigIdentity id = hil::IdentifyRig(Peers(*participant, p));
      if (!id.is_rig) continue;
      auto w = std::make_unique<RigWatch>(mcfg, now);
      w->ctx.domain_id = cfg.domain_id;
      w->ctx.partition = p;
      w->ctx.rig = id.name;
      if (!MakeReaders(*participant, p, &w->readers, &err)) {
        std::fprintf(stderr, "xvert_hil_monitor: rig in partition '%s': %s\n", p.c_str(), err.c_str());
        continue;
      }
      std::fprintf(stderr, "xvert_hil_monitor: rig '%s' found in partition '%s'\n", id.name.c_str(), p.c_str());
      rigs.push_back(std::move(w));
    }
  };

  // The figures of one rig now; its window restarts.
  auto snapshot = [&](RigWatch& w, std::int64_t now) {
    hil::MonitorSnapshot s = w.agg.Snapshot(now);
    const auto matched = w.readers.Matched();
    for (std::size_t i = 0; i < hil::kMonTopics; ++i) s.streams[i].writers = matched[i];
    w.ctx.peers = Peers(*participant, w.ctx.partition);
    if (const hil::RigIdentity id = hil::IdentifyRig(w.ctx.peers); !id.name.empty()) w.ctx.rig = id.name;
    w.agg.CloseWindow(now);
    return s;
  };
  auto report_one = [&](RigWatch& w, std::int64_t now, const char* event) {
    const hil::MonitorSnapshot s = snapshot(w, now);
    if (json) {
      std::printf("%s\n", hil::MonitorJson(w.ctx, s, event).c_str());
    } else {
      if (tty) std::fputs("\033[H\033[2J", stdout);
      std::printf("%s\n", hil::FormatMonitor(w.ctx, s).c_str());
    }
  };
  auto report = [&](std::int64_t now, const char* event) {
    if (!all) {
      report_one(*rigs.front(), now, event);
    } else if (json) {
      for (auto& w : rigs) std::printf("%s\n", hil::MonitorJson(w->ctx, snapshot(*w, now), event).c_str());
    } else {
      std::vector<RigWatch*> order;
      for (auto& w : rigs) order.push_back(w.get());
      std::sort(order.begin(), order.end(), [](const RigWatch* a, const RigWatch* b) {
        return a->ctx.rig != b->ctx.rig ? a->ctx.rig < b->ctx.rig : a->ctx.partition < b->ctx.partition;
      });
      if (tty) std::fputs("\033[H\033[2J", stdout);
      std::printf("xvert hil_monitor --all   domain %d   t %.1f s   rigs %zu\n\n%s\n", cfg.domain_id,
                  double(now - start) * 1e-9, rigs.size(), hil::LabHeader().c_str());
      for (RigWatch* w : order) std::printf("%s\n", hil::FormatLabLine(w->ctx, snapshot(*w, now)).c_str());
      std::printf("\n");
    }
    std::fflush(stdout);
  };

  std::int64_t next_report = start + kReportNs, next_check = start + kCheckNs;
  if (all) discover(start);
  for (auto& w : rigs) {
    w->sim_v = w->agg.Simulator(start);
    w->fc_v = w->agg.Fc(start);
  }
  for (;;) {
    const std::int64_t now = MonoNs();
    if (stop.load() || now >= end) break;
    for (auto& w : rigs) DrainAll(w->readers, w->agg, recorder.get());
    if (now >= next_check) {
      next_check = now + kCheckNs;
      if (all) discover(now);
      bool changed = false;
      for (auto& w : rigs) {
        const hil::SourceVerdict s = w->agg.Simulator(now), f = w->agg.Fc(now);
        const bool this_changed = SilenceChanged(w->sim_v, s) || SilenceChanged(w->fc_v, f);
        w->sim_v = s;
        w->fc_v = f;
        if (this_changed && all && json) {
          report_one(*w, now, "change");  // that rig's line, at once
          std::fflush(stdout);
        }
        changed = changed || this_changed;
      }
      if (changed && !(all && json)) {
        report(now, "change");
        next_report = now + kReportNs;
      }
    }
    if (now >= next_report) {
      report(now, "tick");
      // After a stall, one report now and the next a second later (no burst).
      next_report = std::max(next_report + kReportNs, now + kReportNs / 2);
    }
    SleepNs(kPollNs);
  }
  for (auto& w : rigs) DrainAll(w->readers, w->agg, recorder.get());
  report(MonoNs(), "final");

  int rc = 0;
  if (recorder) {
    recorder->Close();
    std::fprintf(stderr, "xvert_hil_monitor: recorded %" PRIu64 " rows in %s (dropped %" PRIu64 ")%s\n",
                 recorder->rows(), record_dir.c_str(), recorder->dropped_rows(),
                 recorder->write_failed() ? "; WRITE FAILED" : "");
    if (recorder->dropped_rows() > 0 || recorder->write_failed()) rc = 1;
  }
  if (mcap) {
    g_mcap = nullptr;
    const bool ok = mcap->Close();
    std::uint64_t written = 0, dropped = 0;
    std::string per_topic;
    for (std::size_t i = 0; i < hil::McapRecorder::kChannels; ++i) {
      const auto c = mcap->counts(i);
      written += c.written;
      dropped += c.dropped;
      per_topic += (i ? ", " : "") + std::to_string(c.written);
    }
    std::fprintf(stderr,
                 "xvert_hil_monitor: MCAP: %" PRIu64 " messages (%s) in %" PRIu64 " file(s), %" PRIu64
                 " bytes, dropped %" PRIu64 ", latency rows skipped %" PRIu64 "%s%s%s\n",
                 written, per_topic.c_str(), mcap->files(), mcap->bytes(), dropped, mcap->latency_rows_skipped(),
                 mcap->latency_log_incomplete_end() ? " (and an incomplete last row)" : "",
                 ok ? "" : "; WRITE FAILED: ", ok ? "" : mcap->error().c_str());
    if (!ok || dropped > 0) rc = 1;
  }
  return rc;
}
