// Which DDS writer's commands rt_sim takes: the foreign_writer check of
// command_check.hpp, decided in the subscriber thread (not real time: it
// may look the writer up in the discovery data).
//
//   with the in-process responder: only this participant's own writer
//   otherwise: the command writer of one participant of the server role
//     (dds::role::kServer) whose writer is in the rig's partition. The
//     first such writer to send a command is pinned; another server-role
//     writer is refused while the pinned one is alive (it sent within the
//     last `silence_ns`), and pinned in its place once it has fallen
//     silent: a restarted server takes over within a few periods without
//     waiting 10 s for the dead one's DDS lease to expire. Each such
//     change is counted (changes()).
//
// A writer's role comes from its participant's name, which anyone can
// take: this stops a stray or misconfigured participant (a test tool, a
// second rig's server in a wildcard partition), not an attacker who
// imitates the server. The rig's DDS Security identities stop that one.
#pragma once

#include <array>
#include <cstdint>

#include "xvert/dds/participant.hpp"

namespace xvert::sim::node {

class CommandWriterGate {
 public:
  CommandWriterGate(const dds::Participant& participant, bool in_process_responder, std::int64_t silence_ns);

  // True when a command written by `writer_guid` (SampleMeta::writer_guid),
  // taken at now_ns, comes from the command path's writer.
  bool Expected(const std::array<std::uint8_t, 16>& writer_guid, std::int64_t now_ns);

  std::uint64_t changes() const { return changes_; }  // pinned writer replaced by another server's

 private:
  using Prefix = std::array<std::uint8_t, 12>;
  struct Known {
    Prefix prefix{};
    bool server = false;
    std::int64_t checked_ns = 0;
  };
  bool ServerRole(const std::array<std::uint8_t, 16>& writer_guid, const Prefix& prefix, std::int64_t now_ns);

  const dds::Participant& participant_;
  const bool responder_;
  const std::int64_t silence_ns_;
  Prefix own_{};
  bool pinned_ = false;
  Prefix pin_{};
  std::int64_t pin_last_ns_ = 0;
  std::uint64_t changes_ = 0;
  std::array<Known, 8> known_{};  // recent verdicts on other writers, oldest replaced first
  std::size_t next_known_ = 0;
};

}  // namespace xvert::sim::node
