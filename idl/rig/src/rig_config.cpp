#include "xvert/rig/rig_config.hpp"

#include <charconv>
#include <cstdlib>
#include <filesystem>

#include "xvert/yaml/strict_yaml.hpp"

namespace xvert::rig {

using yaml::NonEmptyString;
using yaml::Positive;
using yaml::InInterval;
using yaml::ReadFile;
using yaml::Value;

RigParams LoadRig(const std::string& path) {
  RigParams r;
  ReadFile(path, [&](const Value& root) {
    root.Fields({
        {"name",
         [&](const Value& v) {
           // The rig's name in the DDS discovery data and in the topic names
           // of a lab's bridge (/<name>/...): a plain identifier.
           r.name = NonEmptyString(v);
           const std::string why = dds::RigNameError(r.name);
           v.Require(why.empty(), why);
         }},
        {"dds",
         [&](const Value& s) {
           s.Fields({
               {"domain_id",
                [&](const Value& v) {
                  // DDS domain ids map onto UDP ports; 0..232 is the usable range.
                  r.domain_id = v.Integer();
                  v.Require(r.domain_id >= 0 && r.domain_id <= 232, "must be in [0, 232]");
                }},
               {"partition", [&](const Value& v) { r.partition = NonEmptyString(v); }},
               {"qos_file",
                [&](const Value& v) {
                  const std::filesystem::path q = NonEmptyString(v);
                  r.qos_file = q.is_absolute() ? q.string() : (std::filesystem::path(path).parent_path() / q).string();
                  v.Require(std::filesystem::exists(r.qos_file), "file not found: " + r.qos_file);
                }},
               {"shared_memory", [&](const Value& v) { r.shared_memory = v.Boolean(); }},
               {"initial_peers",
                [&](const Value& v) {
                  v.Require(v.node().IsSequence(), "expected a list of addresses");
                  for (std::size_t i = 0; i < v.node().size(); ++i) r.initial_peers.push_back(NonEmptyString(v.Item(i)));
                }},
           });
         }},
        {"loop",
         [&](const Value& s) {
           s.Fields({
               {"rate_hz", [&](const Value& v) { r.rate_hz = InInterval(v, 0.0, false, 10000.0, true); }},
               {"priority",
                [&](const Value& v) {
                  r.priority = v.Integer();
                  v.Require(r.priority >= 1 && r.priority <= 99, "must be a SCHED_FIFO priority in [1, 99]");
                }},
               {"cpu",
                [&](const Value& v) {
                  r.cpu = v.Integer();
                  v.Require(r.cpu >= -1 && r.cpu < 1024, "must be -1 (not pinned) or a CPU number");
                }},
               {"lock_memory", [&](const Value& v) { r.lock_memory = v.Boolean(); }},
               {"lockstep_timeout_ms", [&](const Value& v) { r.lockstep_timeout_ms = Positive(v); }},
               {"command_apply",
                [&](const Value& v) {
                  r.command_apply = v.String();
                  v.Require(r.command_apply == "arrival" || r.command_apply == "next_frame",
                            "must be arrival or next_frame");
                }},
               {"stale_after_periods",
                [&](const Value& v) {
                  r.stale_after_periods = v.Integer();
                  v.Require(r.stale_after_periods >= 1 && r.stale_after_periods <= 1000, "must be in [1, 1000] periods");
                }},
               {"failsafe",
                [&](const Value& v) {
                  r.failsafe = v.String();
                  v.Require(r.failsafe == "hold" || r.failsafe == "hover" || r.failsafe == "motors_off" ||
                                r.failsafe == "stop",
                            "must be hold, hover, motors_off or stop");
                }},
               {"dds_cpu",
                [&](const Value& v) {
                  r.dds_cpu = v.Integer();
                  v.Require(r.dds_cpu >= -1 && r.dds_cpu < 1024, "must be -1 (not pinned) or a CPU number");
                }},
               {"dds_priority",
                [&](const Value& v) {
                  r.dds_priority = v.Integer();
                  v.Require(r.dds_priority >= 0 && r.dds_priority <= 99, "must be 0 (SCHED_OTHER) or 1..99");
                }},
           });
         }},
        {"security",
         [&](const Value& s) {
           s.Fields({
               {"enabled", [&](const Value& v) { r.security_enabled = v.Boolean(); }},
               {"directory",
                [&](const Value& v) {
                  // May not exist yet: scripts/security_setup.sh makes it,
                  // and a process that needs it names the missing file.
                  const std::filesystem::path d = NonEmptyString(v);
                  r.security_directory =
                      d.is_absolute() ? d.string() : (std::filesystem::path(path).parent_path() / d).lexically_normal().string();
                }},
           });
         }},
        {"fc_link",
         [&](const Value& s) {
           // "a.b.c.d:port", port 1..65535 (the address itself is checked
           // where it is used, by the transport).
           auto endpoint = [](const Value& v) {
             const std::string e = NonEmptyString(v);
             const std::size_t colon = e.rfind(':');
             int port = 0;
             const bool ok = colon != std::string::npos && colon > 0 &&
                             std::from_chars(e.data() + colon + 1, e.data() + e.size(), port).ptr == e.data() + e.size() &&
                             port >= 1 && port <= 65535;
             v.Require(ok, "must be address:port with a port in 1..65535");
             return e;
           };
           s.Fields({
               {"transport",
                [&](const Value& v) {
                  r.fc_transport = NonEmptyString(v);
                  v.Require(r.fc_transport == "udp" || r.fc_transport == "can", "must be udp or can");
                }},
               {"fc_address", [&](const Value& v) { r.fc_address = endpoint(v); }},
               {"bind", [&](const Value& v) { r.fc_bind = endpoint(v); }},
               {"can_interface", [&](const Value& v) { r.can_interface = NonEmptyString(v); }},
               {"can_fd", [&](const Value& v) { r.can_fd = v.Boolean(); }},
               {"can_base_id",
                [&](const Value& v) {
                  r.can_base_id = v.Integer();
                  v.Require(r.can_base_id >= 0 && r.can_base_id <= 0x7FE && r.can_base_id % 2 == 0,
                            "must be an even 11-bit identifier, at most 0x7FE");
                }},
           });
         }},
    });
  });
  return r;
}

void ApplyRigDds(const RigParams& rig, const DdsOverrides& o, dds::DdsConfig* cfg) {
  cfg->domain_id = o.domain_id >= 0 ? o.domain_id : rig.domain_id;
  cfg->partition = o.partition.empty() ? rig.partition : o.partition;
  cfg->qos_file = o.qos_file.empty() ? rig.qos_file : o.qos_file;
  cfg->shared_memory = rig.shared_memory && !o.no_shm;
  cfg->initial_peers = o.initial_peers.empty() ? rig.initial_peers : o.initial_peers;
  cfg->rig_name = o.rig_name.empty() ? rig.name : o.rig_name;
  ApplyRigSecurity(rig, o, cfg);
}

void ApplyRigSecurity(const RigParams& rig, const DdsOverrides& o, dds::DdsConfig* cfg) {
  cfg->security.enabled = rig.security_enabled && !o.no_security;
  const char* env = std::getenv(kSecurityDirEnv);
  cfg->security.directory = !o.security_dir.empty() ? o.security_dir
                            : (env && *env)          ? std::string(env)
                                                     : rig.security_directory;
  cfg->security.role = o.security_role;
}

}  // namespace xvert::rig
