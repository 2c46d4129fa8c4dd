#include "observer_dds.hpp"

#include <cstdio>
#include <stdexcept>

#include "xvert/rig/rig_config.hpp"
#include "xvert/rig/security_flags.hpp"

namespace xvert::hil::observer {

void DeclareRigOptions(CLI::App& app, const std::string& root, const std::string& all_help, ObserverOptions* o) {
  o->rig_path = root + "/config/rig.yaml";
  app.add_option("--rig", o->rig_path, "rig settings: the default domain, partition, QoS file, transports");
  app.add_option("--domain", o->domain, "override the rig's DDS domain")->check(CLI::Range(0, 232));
  app.add_option("--partition", o->partition, "override the rig's DDS partition");
  app.add_flag("--all", o->all, all_help);
  app.add_option("--qos", o->qos, "Fast DDS XML profiles (default: the rig's)");
}

void DeclareTransportOptions(CLI::App& app, ObserverOptions* o) {
  app.add_flag("--no-shm", o->no_shm, "UDPv4 only for DDS (no shared memory, no data sharing)");
  rig::AddSecurityFlags(app, &o->no_security, &o->security_dir);
  app.add_option("--peer", o->peers, "DDS unicast discovery peer, ip or ip:port (repeatable)");
}

bool LoadObserverDds(const CLI::App& app, const ObserverOptions& o, const char* program, dds::DdsConfig* cfg) {
  try {
    const rig::DdsOverrides flags{.domain_id = o.domain, .partition = o.partition, .qos_file = o.qos,
                                  .no_shm = o.no_shm, .initial_peers = o.peers, .rig_name = {},
                                  .no_security = o.no_security, .security_dir = o.security_dir,
                                  .security_role = "monitor"};
    rig::ApplyRigDds(rig::LoadRig(o.rig_path), flags, cfg);
    if (app.count("--partition") > 0) cfg->partition = o.partition;
    if (const std::string why = dds::PartitionError(cfg->partition); !why.empty())
      throw std::runtime_error((app.count("--partition") > 0 ? std::string("--partition") : o.rig_path) + ": " + why);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return false;
  }
  cfg->rig_name.clear();  // an observer: it announces no rig
  return true;
}

std::vector<hil::PeerInfo> Peers(const dds::Participant& p, const std::string& partition) {
  std::vector<hil::PeerInfo> out;
  for (const dds::DiscoveredParticipant& d : p.Discovered(partition))
    out.push_back({d.name, d.guid_prefix, d.rig, d.writes, d.reads});
  return out;
}

}  // namespace xvert::hil::observer
