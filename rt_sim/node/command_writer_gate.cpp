#include "command_writer_gate.hpp"

#include <algorithm>
#include <string>

namespace xvert::sim::node {

namespace {

// A writer found to be of the server role is looked up again after 1 s; one
// that is not (or not yet discovered: its first sample may race its
// discovery callback) after 20 ms, so that a server is never refused for
// long and a flood of foreign commands costs one look-up per 20 ms.
constexpr std::int64_t kServerRecheckNs = 1'000'000'000;
constexpr std::int64_t kOtherRecheckNs = 20'000'000;

std::array<std::uint8_t, 12> PrefixOfHex(const std::string& hex) {
  std::array<std::uint8_t, 12> p{};
  for (std::size_t i = 0; i < p.size() && 2 * i + 1 < hex.size(); ++i)
    p[i] = static_cast<std::uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  return p;
}

}  // namespace

CommandWriterGate::CommandWriterGate(const dds::Participant& participant, bool in_process_responder,
                                     std::int64_t silence_ns)
    : participant_(participant),
      responder_(in_process_responder),
      silence_ns_(silence_ns),
      own_(PrefixOfHex(participant.GuidPrefix())) {}

bool CommandWriterGate::ServerRole(const std::array<std::uint8_t, 16>& writer_guid, const Prefix& prefix,
                                   std::int64_t now_ns) {
  for (const Known& k : known_) {
    if (k.checked_ns == 0 || k.prefix != prefix) continue;
    if (now_ns - k.checked_ns < (k.server ? kServerRecheckNs : kOtherRecheckNs)) return k.server;
  }
  const auto owner = participant_.OwnerOf(writer_guid);
  const bool server = owner && owner->name == dds::role::kServer;
  auto it = std::find_if(known_.begin(), known_.end(), [&](const Known& k) { return k.prefix == prefix; });
  if (it == known_.end()) {
    it = known_.begin() + static_cast<std::ptrdiff_t>(next_known_);
    next_known_ = (next_known_ + 1) % known_.size();
  }
  *it = {prefix, server, now_ns};
  return server;
}

bool CommandWriterGate::Expected(const std::array<std::uint8_t, 16>& writer_guid, std::int64_t now_ns) {
  Prefix prefix;
  std::copy_n(writer_guid.begin(), prefix.size(), prefix.begin());
  if (responder_) return prefix == own_;
  if (pinned_ && prefix == pin_) {
    pin_last_ns_ = now_ns;
    return true;
  }
  if (!ServerRole(writer_guid, prefix, now_ns)) return false;
  if (pinned_ && now_ns - pin_last_ns_ < silence_ns_) return false;  // the pinned server is alive
  if (pinned_) ++changes_;
  pinned_ = true;
  pin_ = prefix;
  pin_last_ns_ = now_ns;
  return true;
}

}  // namespace xvert::sim::node
