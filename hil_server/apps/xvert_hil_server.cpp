// xvert_hil_server: bridges the simulator's DDS topics and the flight
// controller's link (UDP, or CAN with --transport can), and measures every exchange (round trip, FC time,
// network, jitter; on time / late / lost / duplicate / out of order).
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "xvert/hil/server.hpp"
#include "xvert/rig/rig_config.hpp"
#include "xvert/rig/security_flags.hpp"
#include "xvert/rt/stop_signal.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/trim.hpp"

namespace {

namespace hil = xvert::hil;

// The command line as given; the rig's settings fill in what it leaves out.
struct Flags {
  std::string rig_path = std::string(XVERT_SOURCE_DIR) + "/config/rig.yaml";
  std::string vehicle_path = std::string(XVERT_SOURCE_DIR) + "/config/xvert.yaml";
  std::string fc = "127.0.0.1:47801", bind = "127.0.0.1:47800", policy = "hold", partition, log_path, report_json;
  double late_ms = 0.0, lost_ms = 100.0, duration = 0.0;
  int domain = -1, cpu = -2, dscp = -1, sock_priority = -1;
  bool no_shm = false, quiet = false, reliable = false;
  std::vector<std::string> peers;
  double log_max_mb = 0.0, log_max_age_s = 0.0, summary_every_s = 0.0;
  int log_keep = 4;
  std::string summary_jsonl, rig_name;
  bool no_security = false;
  std::string security_dir;
  int fifo = 0, dds_priority = -1;
  // The FC link's transport (drivers/PROTOCOL.md, "Transport" and "CAN mapping").
  std::string transport = "udp", can_if = "can0", can_base = "0x120", candump_log;
  bool can_fd = false;
};

void DeclareFlags(CLI::App& app, Flags* f) {
  app.add_option("--rig", f->rig_path, "rig settings (DDS domain, partition, QoS; loop rate; the FC link)");
  app.add_option("--vehicle", f->vehicle_path, "vehicle parameters (the hover trim for --policy hover)");
  app.add_option("--fc", f->fc, "the flight controller's address:port (the only accepted source; default: the rig's fc_link)");
  app.add_option("--bind", f->bind, "local address:port of the FC link (default: the rig's fc_link)");
  app.add_option("--policy", f->policy, "for a lost reply: hold | hover | cut")->check(CLI::IsMember({"hold", "hover", "cut"}));
  app.add_option("--late-ms", f->late_ms, "a reply later than this is late (default: one simulator period)");
  app.add_option("--lost-ms", f->lost_ms, "a frame without a reply after this is lost");
  app.add_option("--latency-log", f->log_path, "CSV, one row per exchange");
  app.add_option("--latency-log-max-mb", f->log_max_mb, "rotate the latency log at this size [MiB] (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--latency-log-max-age-s", f->log_max_age_s, "rotate the latency log at this age [s] (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--latency-log-keep", f->log_keep, "rotated latency logs kept (.1 newest ... .K)")->check(CLI::Range(0, 1000));
  app.add_option("--summary-every-s", f->summary_every_s, "a soak summary line every S seconds (0: none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--summary-jsonl", f->summary_jsonl, "the soak summaries as JSON lines here");
  app.add_option("--report-json", f->report_json, "the final report as JSON");
  app.add_option("--duration", f->duration, "stop after this many seconds (0: until SIGINT/SIGTERM)");
  app.add_option("--domain", f->domain, "override the rig's DDS domain");
  app.add_option("--partition", f->partition, "override the rig's DDS partition");
  app.add_option("--rig-name", f->rig_name, "override the rig's name (announced in DDS discovery; a lab's monitor shows it)");
  app.add_flag("--no-shm", f->no_shm, "UDPv4 only for DDS");
  xvert::rig::AddSecurityFlags(app, &f->no_security, &f->security_dir);
  app.add_option("--peer", f->peers, "DDS unicast discovery peer (repeatable)");
  app.add_option("--cpu", f->cpu, "pin the server's threads (default: the rig's dds_cpu)");
  app.add_option("--fifo", f->fifo, "run the downlink and uplink threads SCHED_FIFO at this priority (0: SCHED_OTHER)")
      ->check(CLI::Range(0, 99));
  app.add_option("--dds-priority", f->dds_priority,
                 "SCHED_FIFO priority of the DDS threads (0: SCHED_OTHER; default: the rig's loop.dds_priority)")
      ->check(CLI::Range(0, 99));
  app.add_option("--dscp", f->dscp, "DSCP of the FC link's datagrams");
  app.add_option("--socket-priority", f->sock_priority, "SO_PRIORITY of the FC link's socket");
  app.add_flag("--quiet", f->quiet, "no progress lines");
  app.add_flag("--reliable", f->reliable, "reliable frame and command streams (for a simulator in lockstep)");
  app.add_option("--transport", f->transport, "the FC link: udp (--fc, --bind) | can (--can-if); default: the rig's fc_link")
      ->check(CLI::IsMember({"udp", "can"}));
  app.add_option("--can-if", f->can_if, "CAN: the SocketCAN interface (e.g. can0, vcan0)");
  app.add_flag("--can-fd", f->can_fd, "CAN: CAN FD frames (2 per message) instead of classic 8-byte frames");
  app.add_option("--can-base-id", f->can_base, "CAN: the rig's base id, even (downlink base, uplink base + 1)");
  app.add_option("--candump-log", f->candump_log, "CAN: every frame sent and received, in candump -l format");
}

// The rig's and the vehicle's settings, each overridden by its flag when
// given (the FC link's flags into *f). False after saying why.
bool FromRig(const CLI::App& app, Flags* f, hil::ServerOptions* o) {
  try {
    const xvert::rig::RigParams rig = xvert::rig::LoadRig(f->rig_path);
    const xvert::sim::VehicleParams v = xvert::sim::LoadVehicle(f->vehicle_path);
    // The rig's DDS settings, each overridden by its flag when given; an
    // explicit --partition, even an empty one, is taken as given (and
    // refused below when it is not a plain name).
    const xvert::rig::DdsOverrides flags{
        .domain_id = f->domain, .partition = f->partition, .qos_file = {}, .no_shm = f->no_shm,
        .initial_peers = f->peers, .rig_name = f->rig_name, .no_security = f->no_security,
        .security_dir = f->security_dir, .security_role = "server"};
    xvert::rig::ApplyRigDds(rig, flags, &o->dds);
    if (app.count("--partition") > 0) o->dds.partition = f->partition;
    if (const std::string why = xvert::dds::PartitionError(o->dds.partition); !why.empty())
      throw std::runtime_error((app.count("--partition") > 0 ? std::string("--partition") : f->rig_path) + ": " + why);
    o->dds.participant_name = std::string(xvert::dds::role::kServer);
    o->cpu = f->cpu >= -1 ? f->cpu : rig.dds_cpu;
    o->dds_priority = f->dds_priority >= 0 ? f->dds_priority : rig.dds_priority;
    o->rig_name = o->dds.rig_name;
    o->rate_hz = rig.rate_hz;
    // The FC link from the rig's fc_link section, unless a flag says otherwise.
    if (app.count("--transport") == 0) f->transport = rig.fc_transport;
    if (app.count("--fc") == 0) f->fc = rig.fc_address;
    if (app.count("--bind") == 0) f->bind = rig.fc_bind;
    if (app.count("--can-if") == 0) f->can_if = rig.can_interface;
    if (app.count("--can-fd") == 0) f->can_fd = rig.can_fd;
    if (app.count("--can-base-id") == 0) {
      char b[16];
      std::snprintf(b, sizeof b, "0x%X", static_cast<unsigned>(rig.can_base_id));
      f->can_base = b;
    }
    const double period_ms = 1000.0 / rig.rate_hz;
    o->monitor.late_after_ns = static_cast<std::int64_t>((f->late_ms > 0.0 ? f->late_ms : period_ms) * 1e6);
    o->hover_tau = static_cast<float>(xvert::sim::SolveHoverTrim(xvert::sim::VehicleModel(v)).tau_t0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xvert_hil_server: %s\n", e.what());
    return false;
  }
  return true;
}

// The FC link's settings: the loss threshold, the UDP endpoints, the CAN
// interface and base id, the candump log. False after saying why.
bool FcLinkFromFlags(const Flags& f, hil::ServerOptions* o) {
  o->monitor.lost_after_ns = static_cast<std::int64_t>(f.lost_ms * 1e6);
  if (o->monitor.lost_after_ns <= o->monitor.late_after_ns) {
    std::fprintf(stderr, "xvert_hil_server: --lost-ms %g must exceed the late threshold %g ms\n", f.lost_ms,
                 double(o->monitor.late_after_ns) * 1e-6);
    return false;
  }
  if (!xvert::link::ParseEndpoint(f.fc, &o->udp.peer_address, &o->udp.peer_port) ||
      !xvert::link::ParseEndpoint(f.bind, &o->udp.bind_address, &o->udp.bind_port, /*allow_zero_port=*/true)) {
    std::fprintf(stderr, "xvert_hil_server: --fc and --bind take address:port (got '%s', '%s')\n", f.fc.c_str(),
                 f.bind.c_str());
    return false;
  }
  o->udp.dscp = f.dscp;
  o->udp.socket_priority = f.sock_priority;
  hil::ParseTransport(f.transport, &o->transport);
  o->can.interface = f.can_if;
  o->can.fd = f.can_fd;
  try {
    std::size_t used = 0;
    o->can.base_id = static_cast<std::uint32_t>(std::stoul(f.can_base, &used, 0));
    if (used != f.can_base.size()) throw std::invalid_argument(f.can_base);
  } catch (const std::exception&) {
    std::fprintf(stderr, "xvert_hil_server: --can-base-id '%s' is not a number\n", f.can_base.c_str());
    return false;
  }
  if (!xvert::link::IsValidCanBaseId(o->can.base_id)) {
    std::fprintf(stderr, "xvert_hil_server: --can-base-id %s must be even and at most 0x7FE\n", f.can_base.c_str());
    return false;
  }
  if (!f.candump_log.empty() && o->transport != hil::FcTransport::kCan) {
    std::fprintf(stderr, "xvert_hil_server: --candump-log needs --transport can\n");
    return false;
  }
  o->candump_log_path = f.candump_log;
  return true;
}

// The rest of the flags, as given.
void RunSettingsFromFlags(const Flags& f, hil::ServerOptions* o) {
  hil::ParsePolicy(f.policy, &o->policy);
  o->latency_log_path = f.log_path;
  o->latency_log_max_bytes = static_cast<std::uint64_t>(f.log_max_mb * 1024.0 * 1024.0);
  o->latency_log_max_age_s = f.log_max_age_s;
  o->latency_log_keep = f.log_keep;
  o->summary_every_s = f.summary_every_s;
  o->summary_jsonl_path = f.summary_jsonl;
  o->reliable_streams = f.reliable;
  o->report_json_path = f.report_json;
  o->duration_s = f.duration;
  o->progress = !f.quiet;
  o->fifo_priority = f.fifo;
}

// Runs the server until stopped; the report on stdout (and in --report-json).
// Exit status: 0; 2 when it could not run or write the report; 4 when
// latency-log rows were lost.
int Serve(const Flags& f, const hil::ServerOptions& o) {
  const std::atomic<bool>& stop = xvert::rt::InstallStopSignalHandlers();
  if (!f.quiet)
    std::fprintf(stderr, "[hil] FC %s, domain %d partition '%s', policy %s\n",
                 o.transport == hil::FcTransport::kCan
                     ? ("CAN " + f.can_if + (f.can_fd ? " FD" : " classic") + " base id " + f.can_base).c_str()
                     : ("UDP " + f.fc + ", bind " + f.bind).c_str(),
                 o.dds.domain_id, o.dds.partition.c_str(), f.policy.c_str());
  const hil::ServerResult r = hil::RunServer(o, &stop);
  if (!r.ok) {
    std::fprintf(stderr, "xvert_hil_server: %s\n", r.error.c_str());
    return 2;
  }
  std::fputs(hil::FormatServerReport(o, r).c_str(), stdout);
  if (!f.report_json.empty()) {
    std::ofstream out(f.report_json);
    out << hil::ServerReportJson(o, r);
    if (!out) {
      std::fprintf(stderr, "xvert_hil_server: %s: cannot write the report\n", f.report_json.c_str());
      return 2;
    }
  }
  if (r.lost_rows()) {
    std::fprintf(stderr,
                 "xvert_hil_server: rows were lost (latency log: %llu to a full queue, %llu to failed writes; soak "
                 "summaries: %llu lines)\n",
                 static_cast<unsigned long long>(r.log_dropped), static_cast<unsigned long long>(r.log_write_lost),
                 static_cast<unsigned long long>(r.summary_lines_lost));
    return 4;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"HIL server: DDS frames to the flight controller over UDP and its commands back, every exchange timed"};
  Flags f;
  DeclareFlags(app, &f);
  CLI11_PARSE(app, argc, argv);
  hil::ServerOptions o;
  if (!FromRig(app, &f, &o) || !FcLinkFromFlags(f, &o)) return 2;
  RunSettingsFromFlags(f, &o);
  return Serve(f, o);
}
