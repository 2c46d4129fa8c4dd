// xvert_foxglove_bridge: the rig's DDS topics, live, over the Foxglove
// WebSocket protocol (foxglove.websocket.v1), for Foxglove (the app: "Open
// connection", "Foxglove WebSocket", ws://HOST:8765) or any client of the
// protocol. A DDS subscriber like the monitor: it knows only the domain and
// the partition, and the rig never waits for it.
//
//   xvert_foxglove_bridge [--rig config/rig.yaml] [--domain N] [--partition P | --all]
//                         [--address 0.0.0.0] [--port 8765] [--client-queue-kb 1024]
//                         [--sndbuf-kb 0] [--duration S] [--report-json FILE]
//                         [--no-shm] [--peer IP]...
//
// Channels (advertised to every client as it connects):
//   1..6  the six rig topics, named as the DDS topics, encoding "cdr",
//         schemaEncoding "omgidl", schemaName the IDL struct
//         ("xvert::msg::SensorFrame"), schema the text of idl/xvert_msgs.idl;
//         payload: the sample's XCDR1 bytes with their encapsulation header,
//         as in the MCAP recordings (hil/mcap_recorder.hpp);
//   7     "xvert/attitude_error", JSON: the angle between the true
//         attitude (VehicleState.q) and its reference (SensorFrame.q_ref)
//         of the same step, in degrees (as in the MCAP recordings).
// Message timestamps: DDS reception, Unix ns (as MCAP log times). The
// server also sends Time frames (capability "time") every 100 ms.
//
// --all serves every rig of the domain (a lab: one partition per rig, see
// xvert_hil_monitor --all): the rigs are found through DDS discovery as the
// monitor finds them (hil::IdentifyRig), and each rig's seven channels are
// advertised as it is found, under the rig's name:
// "/<rig>/xvert_sensor_frame", ..., "/<rig>/xvert/attitude_error" (the
// partition stands in for a rig that announces no name, or one whose name
// another rig already has). Channel ids: 8 k + 1 .. 8 k + 7 for the k-th
// rig found (k = 0, 1, ...).
//
// Each client has its own bounded queue (--client-queue-kb, hil/foxglove_ws.hpp):
// a client that reads too slowly loses frames, counted per client in the
// report; nothing waits for it.
//
// Exit status: 0; 2 on a bad option, a DDS or a listening failure.
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "fastdds_log.hpp"
#include "observer_dds.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/hil/attitude_error.hpp"
#include "xvert/hil/foxglove_ws.hpp"
#include "xvert/hil/mcap_recorder.hpp"  // RigIdlText
#include "xvert/hil/monitor.hpp"
#include "xvert/msg/topics.hpp"
#include "xvert/rt/run_metadata.hpp"  // JsonQuote
#include "xvert/rt/stop_signal.hpp"

namespace {

using namespace xvert;  // in a .cpp only
namespace observer = xvert::hil::observer;

constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kPollNs = 2'000'000;  // readers drained every 2 ms
constexpr int kPeriodicDepth = 256;          // 1.28 s at 200 Hz
constexpr std::uint32_t kAttitudeErrorChannel = 7;  // after the six topics' 1..6
constexpr std::uint32_t kChannelsPerRig = 8;         // --all: rig k's ids are 8 k + 1 .. 8 k + 7

std::int64_t ClockNs(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

template <class T>
bool Cdr(const T& sample, std::string* out) {
  typename dds::MsgTraits<T>::PubSubType type;  // the generated serializer: the bytes on the wire
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  if (!type.serialize(const_cast<T*>(&sample), &payload)) return false;
  out->assign(reinterpret_cast<const char*>(payload.data), payload.length);
  return true;
}

// One rig's readers (in its partition) and what the bridge made of them.
struct RigFeed {
  std::string label;      // the topic prefix under --all ("" for one rig: the bare topic names)
  std::string partition;
  std::uint32_t base = 0;  // channel ids base + 1 .. base + 7
  std::unique_ptr<dds::Reader<msg::SensorFrame>> frames;
  std::unique_ptr<dds::Reader<msg::ActuatorCommand>> commands;
  std::unique_ptr<dds::Reader<msg::VehicleState>> states;
  std::unique_ptr<dds::Reader<msg::FcTelemetry>> telemetry;
  std::unique_ptr<dds::Reader<msg::LoopStats>> loop_stats;
  std::unique_ptr<dds::Reader<msg::LinkStats>> link_stats;
  std::array<std::uint64_t, hil::kMonTopics> taken{};
  std::uint64_t attitude_errors = 0;
  hil::AttitudeErrorTracker attitude;

  // The six readers in `partition` ("": the participant's own).
  bool Open(dds::Participant& p, const std::string& part, std::string* err) {
    frames = p.MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, dds::Qos::kPeriodic, err, kPeriodicDepth, part);
    if (frames)
      commands = p.MakeReader<msg::ActuatorCommand>(msg::topic::kActuatorCommand, dds::Qos::kPeriodic, err,
                                                    kPeriodicDepth, part);
    if (commands)
      states = p.MakeReader<msg::VehicleState>(msg::topic::kVehicleState, dds::Qos::kPeriodic, err, kPeriodicDepth, part);
    if (states)
      telemetry = p.MakeReader<msg::FcTelemetry>(msg::topic::kFcTelemetry, dds::Qos::kPeriodic, err, kPeriodicDepth, part);
    if (telemetry) loop_stats = p.MakeReader<msg::LoopStats>(msg::topic::kLoopStats, dds::Qos::kStats, err, 0, part);
    if (loop_stats) link_stats = p.MakeReader<msg::LinkStats>(msg::topic::kLinkStats, dds::Qos::kStats, err, 0, part);
    return link_stats != nullptr;
  }

  // Its seven channels, named under the label when there is one.
  std::vector<hil::foxglove::Channel> Channels() const {
    const std::string prefix = label.empty() ? "" : "/" + label + "/";
    std::vector<hil::foxglove::Channel> out;
    for (std::size_t i = 0; i < hil::kMonTopics; ++i) {
      const auto t = static_cast<hil::MonTopic>(i);
      static constexpr const char* kTypes[] = {"xvert::msg::SensorFrame", "xvert::msg::ActuatorCommand",
                                               "xvert::msg::VehicleState", "xvert::msg::FcTelemetry",
                                               "xvert::msg::LoopStats", "xvert::msg::LinkStats"};
      out.push_back({base + static_cast<std::uint32_t>(i + 1), prefix + hil::TopicName(t), "cdr", kTypes[i], "omgidl",
                     std::string(hil::RigIdlText())});
    }
    out.push_back({base + kAttitudeErrorChannel, prefix + std::string(hil::kAttitudeErrorTopic), "json",
                   std::string(hil::kAttitudeErrorSchemaName), "jsonschema", std::string(hil::kAttitudeErrorSchema)});
    return out;
  }
};

struct Bridge {
  hil::foxglove::Server* server = nullptr;
  std::int64_t mono_to_unix_ns = 0;

  template <class T>
  void Drain(RigFeed& f, dds::Reader<T>& r, hil::MonTopic topic) {
    T m;
    dds::SampleMeta meta;
    std::string bytes;
    while (r.Take(&m, &meta)) {
      const std::int64_t rx = meta.reception_mono_ns != 0 ? meta.reception_mono_ns : ClockNs(CLOCK_MONOTONIC);
      const auto ts = static_cast<std::uint64_t>(rx + mono_to_unix_ns);
      ++f.taken[static_cast<std::size_t>(topic)];
      if (Cdr(m, &bytes)) server->Publish(f.base + static_cast<std::uint32_t>(topic) + 1, ts, std::move(bytes));
      OnSample(f, m, ts);
    }
  }
  template <class T>
  void OnSample(RigFeed& f, const T& m, std::uint64_t ts) {
    std::optional<hil::AttitudeErrorTracker::Error> e;
    if constexpr (std::is_same_v<T, msg::SensorFrame>) e = f.attitude.OnFrame(m);
    if constexpr (std::is_same_v<T, msg::VehicleState>) e = f.attitude.OnState(m, static_cast<std::int64_t>(ts), 0);
    if (e) {
      server->Publish(f.base + kAttitudeErrorChannel, static_cast<std::uint64_t>(e->time), std::move(e->json));
      ++f.attitude_errors;
    }
  }
  void DrainAll(RigFeed& f) {
    Drain(f, *f.frames, hil::MonTopic::kSensorFrame);
    Drain(f, *f.commands, hil::MonTopic::kActuatorCommand);
    Drain(f, *f.states, hil::MonTopic::kVehicleState);
    Drain(f, *f.telemetry, hil::MonTopic::kFcTelemetry);
    Drain(f, *f.loop_stats, hil::MonTopic::kLoopStats);
    Drain(f, *f.link_stats, hil::MonTopic::kLinkStats);
  }
};

std::string TakenJson(const std::array<std::uint64_t, hil::kMonTopics>& taken) {
  std::string json = "{";
  for (std::size_t i = 0; i < hil::kMonTopics; ++i)
    json += std::string(i ? ", " : "") + "\"" + hil::TopicName(static_cast<hil::MonTopic>(i)) +
            "\": " + std::to_string(taken[i]);
  return json + "}";
}

struct BridgeOptions {
  observer::ObserverOptions dds;
  std::string report_path, address = "0.0.0.0";
  int port = 8765;
  double duration_s = 0.0, queue_kb = 1024.0, sndbuf_kb = 0.0;
};

void DeclareOptions(CLI::App& app, BridgeOptions* o) {
  observer::DeclareRigOptions(app, XVERT_SOURCE_DIR,
                              "every rig of the domain, found through DDS discovery, under /<rig>/<topic>", &o->dds);
  app.add_option("--address", o->address, "address to listen on");
  app.add_option("--port", o->port, "TCP port (0: any free one, printed)")->check(CLI::Range(0, 65535));
  app.add_option("--client-queue-kb", o->queue_kb, "per client: frames are dropped while this much is queued for it")
      ->check(CLI::Range(1.0, 1048576.0));
  app.add_option("--sndbuf-kb", o->sndbuf_kb, "per client SO_SNDBUF [KiB] (0: the system's)")
      ->check(CLI::Range(0.0, 65536.0));
  app.add_option("--duration", o->duration_s, "stop after S seconds (0: until SIGINT or SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--report-json", o->report_path, "at exit: the clients (sent, dropped), samples taken, CPU");
  observer::DeclareTransportOptions(app, &o->dds);
}

// The bridge's run: Start() makes the feeds of one rig (without --all) and
// the WebSocket server with their channels (false, the reason printed,
// when either fails), Run() drains every feed every 2 ms until stop or
// --duration (with --all looking for new rigs every 100 ms, each advertised
// as it is found), then Report() prints the summary line and writes
// --report-json (1 when it cannot be written).
class FoxgloveRun {
 public:
  FoxgloveRun(const BridgeOptions& o, const dds::DdsConfig& cfg, dds::Participant& participant)
      : o_(o), cfg_(cfg), participant_(participant), server_(ServerOptionsOf(o)) {}

  bool Start() {
    std::string err;
    std::vector<hil::foxglove::Channel> channels;
    if (!o_.dds.all) {
      auto f = std::make_unique<RigFeed>();
      f->partition = cfg_.partition;
      if (!f->Open(participant_, "", &err)) {
        std::fprintf(stderr, "xvert_foxglove_bridge: %s\n", err.c_str());
        return false;
      }
      channels = f->Channels();
      feeds_.push_back(std::move(f));
    }
    if (!server_.Start(channels, &err)) {
      std::fprintf(stderr, "xvert_foxglove_bridge: %s\n", err.c_str());
      return false;
    }
    if (o_.dds.all)
      std::fprintf(stderr, "xvert_foxglove_bridge: ws://%s:%u (every rig of domain %d)\n", o_.address.c_str(),
                   unsigned(server_.port()), cfg_.domain_id);
    else
      std::fprintf(stderr, "xvert_foxglove_bridge: ws://%s:%u (partition %s, domain %d)\n", o_.address.c_str(),
                   unsigned(server_.port()), cfg_.partition.c_str(), cfg_.domain_id);
    return true;
  }

  void Run(const std::atomic<bool>& stop) {
    Bridge b;
    b.server = &server_;
    b.mono_to_unix_ns = ClockNs(CLOCK_REALTIME) - ClockNs(CLOCK_MONOTONIC);
    const std::int64_t start = ClockNs(CLOCK_MONOTONIC);
    const double cpu0 = CpuSeconds();
    const std::int64_t end = o_.duration_s > 0.0 ? start + static_cast<std::int64_t>(o_.duration_s * 1e9) : INT64_MAX;
    const auto drain = [&] {
      for (auto& f : feeds_) b.DrainAll(*f);
    };
    std::int64_t next_discovery = start;
    while (!stop.load() && ClockNs(CLOCK_MONOTONIC) < end) {
      if (o_.dds.all && ClockNs(CLOCK_MONOTONIC) >= next_discovery) {
        Discover();
        next_discovery = ClockNs(CLOCK_MONOTONIC) + 100'000'000;
      }
      drain();
      const timespec ts{0, kPollNs};
      nanosleep(&ts, nullptr);
    }
    drain();
    wall_s_ = double(ClockNs(CLOCK_MONOTONIC) - start) * 1e-9;
    cpu_s_ = CpuSeconds() - cpu0;
    server_.Stop();
  }

  int Report() const {
    const std::vector<hil::foxglove::ClientStats> clients = server_.Clients();
    const std::string json = ReportJson(clients);
    std::fprintf(stderr, "xvert_foxglove_bridge: %" PRIu64 " messages published to %zu client(s) in %.1f s, CPU %.1f %%\n",
                 server_.published(), clients.size(), wall_s_, wall_s_ > 0 ? 100.0 * cpu_s_ / wall_s_ : 0.0);
    if (!o_.report_path.empty()) {
      std::ofstream f(o_.report_path);
      f << json;
      if (!f) {
        std::fprintf(stderr, "xvert_foxglove_bridge: %s: cannot write\n", o_.report_path.c_str());
        return 1;
      }
    }
    return 0;
  }

 private:
  static hil::foxglove::ServerOptions ServerOptionsOf(const BridgeOptions& o) {
    hil::foxglove::ServerOptions so;
    so.address = o.address;
    so.port = static_cast<std::uint16_t>(o.port);
    so.client_queue_bytes = static_cast<std::uint64_t>(o.queue_kb * 1024.0);
    so.socket_send_buffer_bytes = static_cast<int>(o.sndbuf_kb * 1024.0);
    return so;
  }

  // --all: a new rig's readers and channels as soon as DDS discovery shows
  // one (the monitor's rule, hil::IdentifyRig).
  void Discover() {
    const auto known = [&](const std::string& p) {
      return std::any_of(feeds_.begin(), feeds_.end(), [&](const auto& f) { return f->partition == p; });
    };
    observer::ForEachNewRig(participant_, known, [&](const std::string& p, const hil::RigIdentity& id) {
      auto f = std::make_unique<RigFeed>();
      f->partition = p;
      f->label = hil::LabRigLabel(id, p, labels_);
      f->base = kChannelsPerRig * static_cast<std::uint32_t>(feeds_.size());
      std::string err;
      if (!f->Open(participant_, p, &err)) {
        std::fprintf(stderr, "xvert_foxglove_bridge: rig in partition '%s': %s\n", p.c_str(), err.c_str());
        return;
      }
      server_.Advertise(f->Channels());
      std::fprintf(stderr, "xvert_foxglove_bridge: rig '%s' (partition %s) on /%s/...\n", id.name.c_str(), p.c_str(),
                   f->label.c_str());
      labels_.push_back(f->label);
      feeds_.push_back(std::move(f));
    });
  }

  // --report-json: what was published, the samples taken (in all and per
  // rig), the clients, the CPU and wall time.
  std::string ReportJson(const std::vector<hil::foxglove::ClientStats>& clients) const {
    std::array<std::uint64_t, hil::kMonTopics> taken{};
    std::uint64_t attitude_errors = 0;
    std::string rigs_json;
    for (const auto& f : feeds_) {
      for (std::size_t i = 0; i < hil::kMonTopics; ++i) taken[i] += f->taken[i];
      attitude_errors += f->attitude_errors;
      rigs_json += std::string(rigs_json.empty() ? "" : ",") + "\n    {\"label\": " + rt::JsonQuote(f->label) +
                   ", \"partition\": " + rt::JsonQuote(f->partition) + ", \"first_channel\": " +
                   std::to_string(f->base + 1) + ", \"taken\": " + TakenJson(f->taken) +
                   ", \"attitude_errors\": " + std::to_string(f->attitude_errors) + "}";
    }
    std::string json = "{\n  \"published\": " + std::to_string(server_.published()) + ",\n  \"taken\": " +
                       TakenJson(taken) + ",\n  \"rigs\": [" + rigs_json + "\n  ],\n  \"attitude_errors\": " +
                       std::to_string(attitude_errors) + ",\n  \"clients\": [";
    for (std::size_t i = 0; i < clients.size(); ++i) {
      const auto& c = clients[i];
      json += std::string(i ? "," : "") + "\n    {\"id\": " + std::to_string(c.id) + ", \"remote\": \"" + c.remote +
              "\", \"messages_sent\": " + std::to_string(c.messages_sent) +
              ", \"messages_dropped\": " + std::to_string(c.messages_dropped) +
              ", \"bytes_sent\": " + std::to_string(c.bytes_sent) +
              ", \"max_queued_bytes\": " + std::to_string(c.max_queued_bytes) +
              ", \"subscribes\": " + std::to_string(c.subscribes) +
              ", \"unsubscribes\": " + std::to_string(c.unsubscribes) + "}";
    }
    char tail[128];
    std::snprintf(tail, sizeof tail, "\n  ],\n  \"cpu_seconds\": %.3f,\n  \"wall_seconds\": %.3f\n}\n", cpu_s_, wall_s_);
    return json + tail;
  }

  const BridgeOptions& o_;
  const dds::DdsConfig& cfg_;
  dds::Participant& participant_;
  hil::foxglove::Server server_;
  std::vector<std::unique_ptr<RigFeed>> feeds_;  // one rig, or with --all every rig found so far
  std::vector<std::string> labels_;
  double wall_s_ = 0.0, cpu_s_ = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Serve the rig's DDS topics over the Foxglove WebSocket protocol"};
  BridgeOptions o;
  DeclareOptions(app, &o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  dds::DdsConfig cfg;
  if (!observer::LoadObserverDds(app, o.dds, "xvert_foxglove_bridge", &cfg)) return 2;
  cfg.participant_name = "xvert_foxglove_bridge";
  cfg.track_discovery = o.dds.all;
  observer::FastDdsLogToStderr();
  const std::atomic<bool>& stop = rt::InstallStopSignalHandlers();

  std::string err;
  auto participant = dds::Participant::Create(cfg, &err);
  if (!participant) {
    std::fprintf(stderr, "xvert_foxglove_bridge: %s\n", err.c_str());
    return 2;
  }
  FoxgloveRun run(o, cfg, *participant);
  if (!run.Start()) return 2;
  run.Run(stop);
  return run.Report();
}
