// The rig file (config/rig.yaml): where one rig's processes meet (DDS), how
// its real-time loop runs, and where hil_server reaches the flight
// controller; and the one place that turns it into DDS settings (ApplyRigDds),
// shared by xvert_rt_sim, xvert_hil_server and xvert_hil_monitor.
//
// Not real-time: reads files, allocates, throws xvert::yaml::ConfigError.
#pragma once

#include <string>
#include <vector>

#include "xvert/dds/participant.hpp"

namespace xvert::rig {

struct RigParams {
  // The rig's name: announced in its participants' discovery data
  // (dds::DdsConfig::rig_name), the name a lab's monitor and bridge show.
  std::string name;
  // DDS
  int domain_id = 0;
  std::string partition;             // one per rig
  std::string qos_file;              // resolved against the rig file's folder
  bool shared_memory = true;         // false: UDPv4 only
  std::vector<std::string> initial_peers;
  // The real-time loop
  double rate_hz = 200.0;            // must equal 1 / dt_s of the gain preset
  int priority = 80;                 // SCHED_FIFO, 1..99
  int cpu = -1;                      // -1: not pinned
  bool lock_memory = true;
  double lockstep_timeout_ms = 100.0;
  // How a command takes effect in the plant: "arrival" (at its reception
  // instant, inside the period) or "next_frame" (at the next frame); the
  // simulator's sim::ParseApplyMode reads it.
  std::string command_apply = "arrival";
  // The failsafe where the plant is: after this many periods in a row
  // without a new command the command path is stale, and rt_sim holds the
  // last command, commands hover trim, turns the motors off or stops the
  // run: "hold", "hover", "motors_off", "stop" (the simulator's
  // node::ParseFailsafeAction reads it).
  int stale_after_periods = 2;
  std::string failsafe = "hold";
  int dds_cpu = -1;                  // the DDS threads' CPU, -1: not pinned
  int dds_priority = 0;              // the DDS threads' SCHED_FIFO priority, 0: SCHED_OTHER
  // The FC link of hil_server (drivers/PROTOCOL.md): its transport and
  // where it reaches the flight controller. hil_server's flags override.
  std::string fc_transport = "udp";  // udp | can
  std::string fc_address = "127.0.0.1:47801";  // UDP: the FC, the only accepted source
  std::string fc_bind = "127.0.0.1:47800";     // UDP: the server's side
  std::string can_interface = "can0";
  bool can_fd = false;
  int can_base_id = 0x120;           // downlink id; the uplink is base + 1
  // DDS Security (hil_server/README.md, "DDS Security"): on by default; the
  // directory of the CA, the identities and the signed governance and
  // permissions (scripts/security_setup.sh), resolved against the rig
  // file's folder. XVERT_SECURITY_DIR, then a process's --security-dir,
  // override the directory (a lab's own CA).
  bool security_enabled = true;
  std::string security_directory;
};

// config/rig.yaml. Throws xvert::yaml::ConfigError.
RigParams LoadRig(const std::string& path);

// A process's command-line overrides of the rig's DDS settings (--domain,
// --partition, --qos, --no-shm, --peer, --rig-name, --no-security,
// --security-dir); empty or negative: the rig's. security_role is the
// process's own (dds::kSecurityRoles: rt_sim "simulator", hil_server
// "server", the monitors "monitor", ...), not a flag.
struct DdsOverrides {
  int domain_id = -1;
  std::string partition;
  std::string qos_file;
  bool no_shm = false;
  std::vector<std::string> initial_peers;
  std::string rig_name;
  bool no_security = false;
  std::string security_dir;
  std::string security_role;
};

// The environment variable that names a lab's own security directory,
// over the rig file's (a --security-dir flag goes over both).
inline constexpr const char* kSecurityDirEnv = "XVERT_SECURITY_DIR";

// Sets cfg's domain, partition, QoS file, transports, discovery peers, rig
// name and DDS Security (on unless the rig or --no-security turns it off;
// directory: --security-dir, else $XVERT_SECURITY_DIR, else the rig's;
// role: o.security_role) from the rig, each overridden when `o` says so;
// the rest of cfg (participant name, discovery tracking) is left as it is.
void ApplyRigDds(const RigParams& rig, const DdsOverrides& o, dds::DdsConfig* cfg);
// Only the DDS Security part of ApplyRigDds (cfg->security), for the DDS
// tools that take everything else from their own flags (xvert_listen,
// xvert_dds_ping).
void ApplyRigSecurity(const RigParams& rig, const DdsOverrides& o, dds::DdsConfig* cfg);

}  // namespace xvert::rig
