// The DDS side of a rig's observers (xvert_hil_monitor,
// xvert_foxglove_bridge): processes that know only the rig's DDS domain and
// partition, and that the rig never waits for.
//
// Options: --rig, --domain, --partition, --all, --qos, then, after the
// program's own, --no-shm, the DDS Security flags and --peer. The rig's DDS
// settings, each overridden by its flag when given; an explicit
// --partition, even an empty one, is taken as given, and refused when it is
// not a plain name (dds::PartitionError). The observer announces no rig,
// and takes the "monitor" security role.
//
// --all: the rigs of the domain, one partition each, found through DDS
// discovery: a partition is a rig's once the rig's own processes write in
// it (hil::IdentifyRig over its participants).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "xvert/dds/participant.hpp"
#include "xvert/hil/monitor.hpp"

namespace xvert::hil::observer {

struct ObserverOptions {
  std::string rig_path;
  std::string partition, qos;
  int domain = -1;
  bool all = false, no_shm = false, no_security = false;
  std::string security_dir;
  std::vector<std::string> peers;
};

// --rig (default: config/rig.yaml of the source tree at root), --domain,
// --partition, --all (all_help: what it does in this program), --qos.
void DeclareRigOptions(CLI::App& app, const std::string& root, const std::string& all_help, ObserverOptions* o);
// --no-shm, --no-security, --security-dir, --peer.
void DeclareTransportOptions(CLI::App& app, ObserverOptions* o);

// The DDS settings of the options after app parsed them; false, with a line
// "<program>: <why>" on stderr, when the rig file or the partition is
// refused.
bool LoadObserverDds(const CLI::App& app, const ObserverOptions& o, const char* program, dds::DdsConfig* cfg);

// The participants discovered in a partition, as hil/monitor.hpp has them.
std::vector<hil::PeerInfo> Peers(const dds::Participant& p, const std::string& partition);

// --all: for each partition discovery has named that we can join, that
// is_known(partition) does not say is watched already, and that is a
// rig's: on_rig(partition, its identity).
template <class IsKnown, class OnRig>
void ForEachNewRig(const dds::Participant& p, IsKnown&& is_known, OnRig&& on_rig) {
  for (const std::string& part : p.DiscoveredPartitions()) {
    if (!dds::PartitionError(part).empty()) continue;  // one we cannot join (a wildcard, the default one)
    if (is_known(part)) continue;
    const hil::RigIdentity id = hil::IdentifyRig(Peers(p, part));
    if (!id.is_rig) continue;
    on_rig(part, id);
  }
}

}  // namespace xvert::hil::observer
