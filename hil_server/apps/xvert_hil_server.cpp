// xvert_hil_server: bridges the simulator's DDS topics and the flight
// controller's UDP link, and measures every exchange (round trip, FC time,
// network, jitter; on time / late / lost / duplicate / out of order).
#include <cstdio>
#include <fstream>
#include <string>

#include <CLI/CLI.hpp>

#include "xvert/hil/server.hpp"
#include "xvert/rt/stop_signal.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/trim.hpp"

int main(int argc, char** argv) {
  namespace hil = xvert::hil;
  CLI::App app{"HIL server: DDS frames to the flight controller over UDP and its commands back, every exchange timed"};
  const std::string root = XVERT_SOURCE_DIR;
  std::string rig_path = root + "/config/rig.yaml", vehicle_path = root + "/config/xvert.yaml";
  std::string fc = "127.0.0.1:47801", bind = "127.0.0.1:47800", policy = "hold", partition, log_path, report_json;
  double late_ms = 0.0, lost_ms = 100.0, duration = 0.0;
  int domain = -1, cpu = -2, dscp = -1, sock_priority = -1;
  bool no_shm = false, quiet = false, reliable = false;
  std::vector<std::string> peers;
  app.add_option("--rig", rig_path, "rig settings (DDS domain, partition, QoS; loop rate)");
  app.add_option("--vehicle", vehicle_path, "vehicle parameters (the hover trim for --policy hover)");
  app.add_option("--fc", fc, "the flight controller's address:port (the only accepted source)");
  app.add_option("--bind", bind, "local address:port of the FC link");
  app.add_option("--policy", policy, "for a lost reply: hold | hover | cut")->check(CLI::IsMember({"hold", "hover", "cut"}));
  app.add_option("--late-ms", late_ms, "a reply later than this is late (default: one simulator period)");
  app.add_option("--lost-ms", lost_ms, "a frame without a reply after this is lost");
  app.add_option("--latency-log", log_path, "CSV, one row per exchange");
  app.add_option("--report-json", report_json, "the final report as JSON");
  app.add_option("--duration", duration, "stop after this many seconds (0: until SIGINT/SIGTERM)");
  app.add_option("--domain", domain, "override the rig's DDS domain");
  app.add_option("--partition", partition, "override the rig's DDS partition");
  app.add_flag("--no-shm", no_shm, "UDPv4 only for DDS");
  app.add_option("--peer", peers, "DDS unicast discovery peer (repeatable)");
  app.add_option("--cpu", cpu, "pin the server's threads (default: the rig's dds_cpu)");
  app.add_option("--dscp", dscp, "DSCP of the FC link's datagrams");
  app.add_option("--socket-priority", sock_priority, "SO_PRIORITY of the FC link's socket");
  app.add_flag("--quiet", quiet, "no progress lines");
  app.add_flag("--reliable", reliable, "reliable frame and command streams (for a simulator in lockstep)");
  CLI11_PARSE(app, argc, argv);

  hil::ServerOptions o;
  try {
    const xvert::sim::RigParams rig = xvert::sim::LoadRig(rig_path);
    const xvert::sim::VehicleParams v = xvert::sim::LoadVehicle(vehicle_path);
    o.dds.domain_id = domain >= 0 ? domain : rig.domain_id;
    o.dds.partition = partition.empty() ? rig.partition : partition;
    o.dds.qos_file = rig.qos_file;
    o.dds.shared_memory = rig.shared_memory && !no_shm;
    o.dds.initial_peers = peers.empty() ? rig.initial_peers : peers;
    o.dds.participant_name = "xvert_hil_server";
    o.cpu = cpu >= -1 ? cpu : rig.dds_cpu;
    o.rig_name = rig.name;
    o.rate_hz = rig.rate_hz;
    const double period_ms = 1000.0 / rig.rate_hz;
    o.monitor.late_after_ns = static_cast<std::int64_t>((late_ms > 0.0 ? late_ms : period_ms) * 1e6);
    o.hover_tau = static_cast<float>(xvert::sim::SolveHoverTrim(xvert::sim::VehicleModel(v)).tau_t0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xvert_hil_server: %s\n", e.what());
    return 2;
  }
  o.monitor.lost_after_ns = static_cast<std::int64_t>(lost_ms * 1e6);
  if (o.monitor.lost_after_ns <= o.monitor.late_after_ns) {
    std::fprintf(stderr, "xvert_hil_server: --lost-ms %g must exceed the late threshold %g ms\n", lost_ms,
                 double(o.monitor.late_after_ns) * 1e-6);
    return 2;
  }
  if (!xvert::link::ParseEndpoint(fc, &o.udp.peer_address, &o.udp.peer_port) ||
      !xvert::link::ParseEndpoint(bind, &o.udp.bind_address, &o.udp.bind_port, /*allow_zero_port=*/true)) {
    std::fprintf(stderr, "xvert_hil_server: --fc and --bind take address:port (got '%s', '%s')\n", fc.c_str(),
                 bind.c_str());
    return 2;
  }
  o.udp.dscp = dscp;
  o.udp.socket_priority = sock_priority;
  hil::ParsePolicy(policy, &o.policy);
  o.latency_log_path = log_path;
  o.reliable_streams = reliable;
  o.report_json_path = report_json;
  o.duration_s = duration;
  o.progress = !quiet;

  const std::atomic<bool>& stop = xvert::rt::InstallStopSignalHandlers();
  if (!quiet)
    std::fprintf(stderr, "[hil] FC %s, bind %s, domain %d partition '%s', policy %s\n", fc.c_str(), bind.c_str(),
                 o.dds.domain_id, o.dds.partition.c_str(), policy.c_str());
  const hil::ServerResult r = hil::RunServer(o, &stop);
  if (!r.ok) {
    std::fprintf(stderr, "xvert_hil_server: %s\n", r.error.c_str());
    return 2;
  }
  std::fputs(hil::FormatServerReport(o, r).c_str(), stdout);
  if (!report_json.empty()) {
    std::ofstream out(report_json);
    out << hil::ServerReportJson(o, r);
    if (!out) {
      std::fprintf(stderr, "xvert_hil_server: %s: cannot write the report\n", report_json.c_str());
      return 2;
    }
  }
  return 0;
}
