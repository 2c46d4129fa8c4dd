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
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "fastdds_log.hpp"
#include "observer_dds.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/hil/mcap_recorder.hpp"
#include "xvert/hil/monitor.hpp"
#include "xvert/hil/monitor_csv.hpp"
#include "xvert/msg/topics.hpp"
#include "xvert/rt/stop_signal.hpp"

namespace {

using namespace xvert;  // in a .cpp only
namespace observer = xvert::hil::observer;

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

struct MonitorOptions {
  observer::ObserverOptions dds;
  std::string record_dir, mcap_path, latency_log;
  bool json = false;
  double mcap_max_mb = 0.0, mcap_max_s = 0.0;
  double duration_s = 0.0, fc_silent_ms = 250.0;
};

void DeclareOptions(CLI::App& app, MonitorOptions* o) {
  observer::DeclareRigOptions(app, XVERT_SOURCE_DIR,
                              "every rig of the domain (found through DDS discovery), one line (or JSON object) per rig",
                              &o->dds);
  app.add_flag("--json", o->json, "one JSON object per line, once a second (and at once when a verdict changes)");
  app.add_option("--record", o->record_dir, "write every sample of every topic to DIR/<topic>.csv (DIR must exist)");
  app.add_option("--record-mcap", o->mcap_path, "write every sample of every topic to an MCAP file");
  app.add_option("--mcap-max-mb", o->mcap_max_mb,
                 "rotate the MCAP file at this size [MiB] (0: never): FILE_000.mcap, ...")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--mcap-max-s", o->mcap_max_s, "rotate the MCAP file at this age [s] (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--latency-log", o->latency_log, "hil_server's --latency-log CSV: followed into the MCAP file");
  app.add_option("--duration", o->duration_s, "stop after S seconds (0: until SIGINT or SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  observer::DeclareTransportOptions(app, &o->dds);
  app.add_option("--fc-silent-ms", o->fc_silent_ms, "the FC is not answering after this long without a reply")
      ->check(CLI::Range(10.0, 10000.0));
}

// --record and --record-mcap: opened before the participant (2, the reason
// printed, when one cannot be), closed after the last drain, when Close()
// prints what each wrote and says 1 if either lost rows or could not write.
class Recordings {
 public:
  int Open(const MonitorOptions& o, const dds::DdsConfig& cfg) {
    std::string err;
    if (!o.record_dir.empty()) {
      csv_ = std::make_unique<Recorder>();
      if (!csv_->Open(o.record_dir, &err)) {
        std::fprintf(stderr, "xvert_hil_monitor: --record: %s\n", err.c_str());
        return 2;
      }
    }
    if (!o.mcap_path.empty()) {
      hil::McapRecorder::Options mo;
      mo.path = o.mcap_path;
      mo.max_bytes = static_cast<std::uint64_t>(o.mcap_max_mb * 1024.0 * 1024.0);
      mo.max_s = o.mcap_max_s;
      mo.latency_log_path = o.latency_log;
      mo.domain_id = cfg.domain_id;
      mo.partition = cfg.partition;
      mcap_ = std::make_unique<hil::McapRecorder>();
      if (!mcap_->Open(mo, &err)) {
        std::fprintf(stderr, "xvert_hil_monitor: --record-mcap: %s\n", err.c_str());
        return 2;
      }
      g_mcap = mcap_.get();
    } else if (!o.latency_log.empty() || o.mcap_max_mb > 0.0 || o.mcap_max_s > 0.0) {
      std::fprintf(stderr, "xvert_hil_monitor: --latency-log, --mcap-max-mb and --mcap-max-s need --record-mcap\n");
      return 2;
    }
    return 0;
  }

  Recorder* csv() const { return csv_.get(); }

  int Close(const std::string& record_dir) {
    int rc = 0;
    if (csv_) {
      csv_->Close();
      std::fprintf(stderr, "xvert_hil_monitor: recorded %" PRIu64 " rows in %s (dropped %" PRIu64 ")%s\n",
                   csv_->rows(), record_dir.c_str(), csv_->dropped_rows(), csv_->write_failed() ? "; WRITE FAILED" : "");
      if (csv_->dropped_rows() > 0 || csv_->write_failed()) rc = 1;
    }
    if (mcap_ && CloseMcap() != 0) rc = 1;
    return rc;
  }

 private:
  int CloseMcap() {
    g_mcap = nullptr;
    const bool ok = mcap_->Close();
    std::uint64_t written = 0, dropped = 0;
    std::string per_topic;
    for (std::size_t i = 0; i < hil::McapRecorder::kChannels; ++i) {
      const auto c = mcap_->counts(i);
      written += c.written;
      dropped += c.dropped;
      per_topic += (i ? ", " : "") + std::to_string(c.written);
    }
    std::fprintf(stderr,
                 "xvert_hil_monitor: MCAP: %" PRIu64 " messages (%s) in %" PRIu64 " file(s), %" PRIu64
                 " bytes, dropped %" PRIu64 ", latency rows skipped %" PRIu64 "%s%s%s\n",
                 written, per_topic.c_str(), mcap_->files(), mcap_->bytes(), dropped, mcap_->latency_rows_skipped(),
                 mcap_->latency_log_incomplete_end() ? " (and an incomplete last row)" : "",
                 ok ? "" : "; WRITE FAILED: ", ok ? "" : mcap_->error().c_str());
    return !ok || dropped > 0 ? 1 : 0;
  }

  std::unique_ptr<Recorder> csv_;
  std::unique_ptr<hil::McapRecorder> mcap_;
};

// The watch of one rig (its partition), or with --all of every rig found so
// far, and its reports: once a second ("tick"), at once when a source goes
// silent or comes back ("change": the verdicts are re-evaluated every
// 100 ms, and the once-a-second rhythm restarts from such a report), and at
// the end ("final"). A terminal block per report (the screen cleared first
// when stdout is a terminal), with --all a line per rig sorted by name and
// partition, or with --json a JSON object per rig; under --all --json a
// changed rig's object is printed alone, at once. Every snapshot closes
// the rig's window.
class Monitor {
 public:
  Monitor(const MonitorOptions& o, const dds::DdsConfig& cfg, const hil::MonitorConfig& mcfg,
          dds::Participant& participant, Recorder* csv)
      : o_(o), cfg_(cfg), mcfg_(mcfg), participant_(participant), csv_(csv), tty_(isatty(STDOUT_FILENO) == 1),
        start_(MonoNs()) {}

  // Without --all: the readers of the participant's own partition; false
  // with the reason printed when they cannot be made.
  bool WatchOwnPartition() {
    if (o_.dds.all) return true;
    auto w = std::make_unique<RigWatch>(mcfg_, start_);
    w->ctx.domain_id = cfg_.domain_id;
    w->ctx.partition = cfg_.partition;
    std::string err;
    if (!MakeReaders(participant_, "", &w->readers, &err)) {
      std::fprintf(stderr, "xvert_hil_monitor: %s\n", err.c_str());
      return false;
    }
    rigs_.push_back(std::move(w));
    return true;
  }

  // Until stop or --duration; then the last drain and the final report.
  void Run(const std::atomic<bool>& stop) {
    const std::int64_t end = o_.duration_s > 0.0 ? start_ + static_cast<std::int64_t>(o_.duration_s * 1e9) : INT64_MAX;
    std::int64_t next_report = start_ + kReportNs, next_check = start_ + kCheckNs;
    if (o_.dds.all) Discover(start_);
    for (auto& w : rigs_) {
      w->sim_v = w->agg.Simulator(start_);
      w->fc_v = w->agg.Fc(start_);
    }
    for (;;) {
      const std::int64_t now = MonoNs();
      if (stop.load() || now >= end) break;
      for (auto& w : rigs_) DrainAll(w->readers, w->agg, csv_);
      if (now >= next_check) {
        next_check = now + kCheckNs;
        if (Check(now)) {
          Report(now, "change");
          next_report = now + kReportNs;
        }
      }
      if (now >= next_report) {
        Report(now, "tick");
        // After a stall, one report now and the next a second later (no burst).
        next_report = std::max(next_report + kReportNs, now + kReportNs / 2);
      }
      SleepNs(kPollNs);
    }
    for (auto& w : rigs_) DrainAll(w->readers, w->agg, csv_);
    Report(MonoNs(), "final");
  }

 private:
  // --all: readers of its own for each new rig discovery shows.
  void Discover(std::int64_t now) {
    const auto known = [&](const std::string& p) {
      return std::any_of(rigs_.begin(), rigs_.end(), [&](const auto& w) { return w->ctx.partition == p; });
    };
    observer::ForEachNewRig(participant_, known, [&](const std::string& p, const hil::RigIdentity& id) {
      auto w = std::make_unique<RigWatch>(mcfg_, now);
      w->ctx.domain_id = cfg_.domain_id;
      w->ctx.partition = p;
      w->ctx.rig = id.name;
      std::string err;
      if (!MakeReaders(participant_, p, &w->readers, &err)) {
        std::fprintf(stderr, "xvert_hil_monitor: rig in partition '%s': %s\n", p.c_str(), err.c_str());
        return;
      }
      std::fprintf(stderr, "xvert_hil_monitor: rig '%s' found in partition '%s'\n", id.name.c_str(), p.c_str());
      rigs_.push_back(std::move(w));
    });
  }

  // The verdicts re-evaluated (and, with --all, new rigs looked for): true
  // when a source went silent or came back and the report is due now
  // (under --all --json the changed rig's object is printed here instead).
  bool Check(std::int64_t now) {
    if (o_.dds.all) Discover(now);
    bool changed = false;
    for (auto& w : rigs_) {
      const hil::SourceVerdict s = w->agg.Simulator(now), f = w->agg.Fc(now);
      const bool this_changed = SilenceChanged(w->sim_v, s) || SilenceChanged(w->fc_v, f);
      w->sim_v = s;
      w->fc_v = f;
      if (this_changed && o_.dds.all && o_.json) {
        ReportOne(*w, now, "change");  // that rig's line, at once
        std::fflush(stdout);
      }
      changed = changed || this_changed;
    }
    return changed && !(o_.dds.all && o_.json);
  }

  // The figures of one rig now; its window restarts.
  hil::MonitorSnapshot Snapshot(RigWatch& w, std::int64_t now) {
    hil::MonitorSnapshot s = w.agg.Snapshot(now);
    const auto matched = w.readers.Matched();
    for (std::size_t i = 0; i < hil::kMonTopics; ++i) s.streams[i].writers = matched[i];
    w.ctx.peers = observer::Peers(participant_, w.ctx.partition);
    if (const hil::RigIdentity id = hil::IdentifyRig(w.ctx.peers); !id.name.empty()) w.ctx.rig = id.name;
    w.agg.CloseWindow(now);
    return s;
  }

  void ReportOne(RigWatch& w, std::int64_t now, const char* event) {
    const hil::MonitorSnapshot s = Snapshot(w, now);
    if (o_.json) {
      std::printf("%s\n", hil::MonitorJson(w.ctx, s, event).c_str());
    } else {
      if (tty_) std::fputs("\033[H\033[2J", stdout);
      std::printf("%s\n", hil::FormatMonitor(w.ctx, s).c_str());
    }
  }

  void Report(std::int64_t now, const char* event) {
    if (!o_.dds.all) {
      ReportOne(*rigs_.front(), now, event);
    } else if (o_.json) {
      for (auto& w : rigs_) std::printf("%s\n", hil::MonitorJson(w->ctx, Snapshot(*w, now), event).c_str());
    } else {
      ReportLab(now);
    }
    std::fflush(stdout);
  }

  // --all on a terminal: a line per rig, by name, then partition.
  void ReportLab(std::int64_t now) {
    std::vector<RigWatch*> order;
    for (auto& w : rigs_) order.push_back(w.get());
    std::sort(order.begin(), order.end(), [](const RigWatch* a, const RigWatch* b) {
      return a->ctx.rig != b->ctx.rig ? a->ctx.rig < b->ctx.rig : a->ctx.partition < b->ctx.partition;
    });
    if (tty_) std::fputs("\033[H\033[2J", stdout);
    std::printf("xvert hil_monitor --all   domain %d   t %.1f s   rigs %zu\n\n%s\n", cfg_.domain_id,
                double(now - start_) * 1e-9, rigs_.size(), hil::LabHeader().c_str());
    for (RigWatch* w : order) std::printf("%s\n", hil::FormatLabLine(w->ctx, Snapshot(*w, now)).c_str());
    std::printf("\n");
  }

  const MonitorOptions& o_;
  const dds::DdsConfig& cfg_;
  const hil::MonitorConfig& mcfg_;
  dds::Participant& participant_;
  Recorder* csv_;
  const bool tty_;
  const std::int64_t start_;
  std::vector<std::unique_ptr<RigWatch>> rigs_;  // one rig (its partition), or with --all every rig found so far
};

// The DDS settings and the monitor's thresholds of the options; false, the
// reason printed, when they are refused.
bool Configure(const CLI::App& app, const MonitorOptions& o, dds::DdsConfig* cfg, hil::MonitorConfig* mcfg) {
  if (!observer::LoadObserverDds(app, o.dds, "xvert_hil_monitor", cfg)) return false;
  cfg->participant_name = std::string(dds::role::kMonitor);
  cfg->track_discovery = true;
  if (o.dds.all && (!o.record_dir.empty() || !o.mcap_path.empty())) {
    std::fprintf(stderr, "xvert_hil_monitor: --all shows the rigs; record one rig at a time (--partition P --record...)\n");
    return false;
  }
  mcfg->fc_silent_after_ns = static_cast<std::int64_t>(o.fc_silent_ms * 1e6);
  mcfg->stream_silent_after_ns = std::max(mcfg->stream_silent_after_ns, mcfg->fc_silent_after_ns);
  std::string err;
  if (!mcfg->Validate(&err)) {
    std::fprintf(stderr, "xvert_hil_monitor: %s\n", err.c_str());
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Monitor a running xvert rig from its DDS topics (rates, link, loop, attitude, who is connected)"};
  MonitorOptions o;
  DeclareOptions(app, &o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  dds::DdsConfig cfg;
  hil::MonitorConfig mcfg;
  if (!Configure(app, o, &cfg, &mcfg)) return 2;

  observer::FastDdsLogToStderr();
  const std::atomic<bool>& stop = rt::InstallStopSignalHandlers();
  Recordings recordings;
  if (const int rc = recordings.Open(o, cfg); rc != 0) return rc;
  std::string err;
  auto participant = dds::Participant::Create(cfg, &err);
  if (!participant) {
    std::fprintf(stderr, "xvert_hil_monitor: %s\n", err.c_str());
    return 2;
  }
  Monitor monitor(o, cfg, mcfg, *participant, recordings.csv());
  if (!monitor.WatchOwnPartition()) return 2;
  monitor.Run(stop);
  return recordings.Close(o.record_dir);
}
