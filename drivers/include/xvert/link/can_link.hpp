// The FC link's two directions over CAN, on top of can_mapping.hpp
// (drivers/PROTOCOL.md, "CAN mapping"): CanMessageReceiver dispatches the
// frames of one bus by identifier into one Reassembler per direction, so that
// the HIL server (uplink), the emulated FC (downlink) and the offline replay
// of a candump log (both) reassemble with the same code. Decoding the
// reassembled bytes (DecodeDownlink / DecodeUplink, CRC-32 included) stays
// with the caller, on the same path as a UDP datagram.
//
// Portable like can_mapping.hpp: header-only, no heap, no OS calls. Push is
// real-time safe.
#pragma once

#include <cstddef>
#include <cstdint>

#include "xvert/link/can_mapping.hpp"
#include "xvert/link/protocol.hpp"

namespace xvert::link {

enum class CanDirection : std::uint8_t { kNone, kDownlink, kUplink };

class CanMessageReceiver {
 public:
  // base_id: the rig's base id (even, IsValidCanBaseId). A side that only
  // listens to one direction turns the other off: its frames are then
  // counted as foreign (on a bus, the other direction's id from someone
  // else: a second server or FC on the rig, or a wrong base id).
  struct Counters {
    std::uint64_t frames = 0;        // frames pushed
    std::uint64_t foreign_id = 0;    // frames of an identifier this side does not take
    Reassembler::Counters downlink{}, uplink{};
  };

  constexpr CanMessageReceiver(std::uint32_t base_id, bool take_downlink, bool take_uplink)
      : base_id_(base_id), take_down_(take_downlink), take_up_(take_uplink) {}

  // One frame. Returns the direction of the message it completed (its bytes
  // at message(direction), kDownlinkSize or kUplinkSize long, until the next
  // Push of that direction), or kNone.
  constexpr CanDirection Push(const CanFrame& f) {
    ++frames_;
    if (take_down_ && f.id == CanDownlinkId(base_id_)) {
      return down_.Push(f) == Reassembler::Result::kComplete ? CanDirection::kDownlink : CanDirection::kNone;
    }
    if (take_up_ && f.id == CanUplinkId(base_id_)) {
      return up_.Push(f) == Reassembler::Result::kComplete ? CanDirection::kUplink : CanDirection::kNone;
    }
    ++foreign_id_;
    return CanDirection::kNone;
  }

  constexpr const std::uint8_t* message(CanDirection d) const {
    return d == CanDirection::kDownlink ? down_.message() : up_.message();
  }
  static constexpr std::size_t MessageSize(CanDirection d) {
    return d == CanDirection::kDownlink ? kDownlinkSize : kUplinkSize;
  }
  constexpr Counters counters() const { return {frames_, foreign_id_, down_.counters(), up_.counters()}; }
  constexpr std::uint32_t base_id() const { return base_id_; }

 private:
  std::uint32_t base_id_;
  bool take_down_, take_up_;
  Reassembler down_{kDownlinkSize};
  Reassembler up_{kUplinkSize};
  std::uint64_t frames_ = 0, foreign_id_ = 0;
};

// Every frame that the reassembly rejected or ignored (all causes but
// `complete`), for a one-number summary.
constexpr std::uint64_t RejectedFragments(const Reassembler::Counters& c) {
  return c.duplicate_fragments + c.out_of_order_fragments + c.bad_header + c.wrong_length;
}

}  // namespace xvert::link
