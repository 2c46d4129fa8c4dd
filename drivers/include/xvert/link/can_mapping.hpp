// Mapping of the FC-link messages (protocol.hpp: downlink 96 B, uplink 84 B)
// onto CAN frames, for a SocketCAN transport. Specification:
// drivers/PROTOCOL.md, "CAN mapping". Two variants:
//
//   classic CAN: 8-byte frames = 1 header byte + 7 message bytes; the downlink
//                takes 14 frames (the last one 6 bytes), the uplink 12.
//   CAN FD:      a 64-byte frame (1 header + 63 message bytes) and one
//                continuation frame holding the rest, padded with zeros to
//                the next valid CAN FD length (downlink 48 B, uplink 24 B).
//
// Header byte: bits 7..5 = message sequence number mod 8, bits 4..1 =
// fragment index (0..15), bit 0 = last fragment. A message is reassembled
// only from all its fragments, in order, with one sequence number; the
// result is handed to DecodeDownlink / DecodeUplink, whose CRC-32 protects
// the reassembled bytes.
//
// Portable like protocol.hpp: header-only, no heap, no exceptions, no OS
// calls; the same code builds for the firmware. Step-safe: Fragment and
// Reassembler::Push do no allocation and run in bounded time.
#pragma once

#include <cstddef>
#include <cstdint>

namespace xvert::link {

// One CAN or CAN FD frame, without the kernel's struct layout. id is the
// 11-bit standard identifier, or a 29-bit one with kCanEffFlag set (the
// value of Linux's CAN_EFF_FLAG, so that it maps to can_id unchanged).
// len is the payload length: 0..8 classic, a valid CAN FD length when fd.
struct CanFrame {
  std::uint32_t id = 0;
  std::uint8_t len = 0;
  std::uint8_t data[64] = {};
  bool fd = false;
};

inline constexpr std::uint32_t kCanEffFlag = 0x80000000u;
inline constexpr std::uint32_t kCanSffMask = 0x000007FFu;
inline constexpr std::uint32_t kCanEffMask = 0x1FFFFFFFu;

// Identifiers (PROTOCOL.md, "Identifiers"): a rig's base id is even, so
// that one filter (id = base, mask = kCanRigFilterMask) admits exactly
// base + 0 (downlink) and base + 1 (uplink).
inline constexpr std::uint32_t kCanDefaultBaseId = 0x120u;
inline constexpr std::uint32_t kCanRigFilterMask = 0x7FEu;
constexpr bool IsValidCanBaseId(std::uint32_t base) { return (base & 1u) == 0 && base + 1u <= kCanSffMask; }
constexpr std::uint32_t CanDownlinkId(std::uint32_t base) { return base; }
constexpr std::uint32_t CanUplinkId(std::uint32_t base) { return base + 1u; }

// Header byte.
inline constexpr std::uint8_t kCanSeqShift = 5;
inline constexpr std::uint8_t kCanSeqMask = 0x07u;     // after the shift
inline constexpr std::uint8_t kCanIndexShift = 1;
inline constexpr std::uint8_t kCanIndexMask = 0x0Fu;   // after the shift
inline constexpr std::uint8_t kCanLastFlag = 0x01u;
inline constexpr std::size_t kCanMaxFragments = 16;    // 4-bit index

inline constexpr std::size_t kCanClassicFrameLen = 8;
inline constexpr std::size_t kCanFdFrameLen = 64;
inline constexpr std::size_t kCanClassicChunk = kCanClassicFrameLen - 1;  // message bytes per frame
inline constexpr std::size_t kCanFdChunk = kCanFdFrameLen - 1;
// The longest message each variant carries (16 fragments).
inline constexpr std::size_t kCanClassicMaxMessage = kCanMaxFragments * kCanClassicChunk;  // 112
inline constexpr std::size_t kCanFdMaxMessage = kCanMaxFragments * kCanFdChunk;            // 1008
// The Reassembler's buffer: the FC-link messages fit either variant.
inline constexpr std::size_t kCanReassemblyCapacity = 128;
static_assert(kCanReassemblyCapacity >= 96 && kCanClassicMaxMessage >= 96, "downlink fits");

constexpr std::uint8_t MakeCanHeader(std::uint8_t msg_seq, std::size_t index, bool last) {
  return static_cast<std::uint8_t>(((msg_seq & kCanSeqMask) << kCanSeqShift) |
                                   ((static_cast<unsigned>(index) & kCanIndexMask) << kCanIndexShift) |
                                   (last ? kCanLastFlag : 0u));
}
constexpr std::uint8_t CanHeaderSeq(std::uint8_t h) { return static_cast<std::uint8_t>((h >> kCanSeqShift) & kCanSeqMask); }
constexpr std::size_t CanHeaderIndex(std::uint8_t h) { return (h >> kCanIndexShift) & kCanIndexMask; }
constexpr bool CanHeaderLast(std::uint8_t h) { return (h & kCanLastFlag) != 0; }

// The smallest valid CAN FD payload length >= len (0..8, 12, 16, 20, 24, 32,
// 48, 64), or 0 above 64.
constexpr std::size_t CanFdPaddedLen(std::size_t len) {
  if (len <= 8) return len;
  constexpr std::size_t kSteps[] = {12, 16, 20, 24, 32, 48, 64};
  for (std::size_t s : kSteps) {
    if (len <= s) return s;
  }
  return 0;
}
constexpr bool IsValidCanFdLen(std::size_t len) { return len <= 64 && CanFdPaddedLen(len) == len; }

// Number of frames carrying a message of msg_len bytes (0 if it does not fit).
constexpr std::size_t CanFragmentCount(std::size_t msg_len, bool fd) {
  const std::size_t chunk = fd ? kCanFdChunk : kCanClassicChunk;
  if (msg_len == 0 || msg_len > kCanMaxFragments * chunk) return 0;
  return (msg_len + chunk - 1) / chunk;
}

// Payload length of fragment `index` of a msg_len-byte message (0 if none).
constexpr std::size_t CanFragmentLen(std::size_t msg_len, bool fd, std::size_t index) {
  const std::size_t n = CanFragmentCount(msg_len, fd);
  if (index >= n) return 0;
  const std::size_t chunk = fd ? kCanFdChunk : kCanClassicChunk;
  if (index + 1 < n) return chunk + 1;
  const std::size_t raw = 1 + (msg_len - index * chunk);
  return fd ? CanFdPaddedLen(raw) : raw;
}

static_assert(CanFragmentCount(96, false) == 14 && CanFragmentLen(96, false, 13) == 6, "classic downlink");
static_assert(CanFragmentCount(84, false) == 12 && CanFragmentLen(84, false, 11) == 8, "classic uplink");
static_assert(CanFragmentCount(96, true) == 2 && CanFragmentLen(96, true, 1) == 48, "FD downlink");
static_assert(CanFragmentCount(84, true) == 2 && CanFragmentLen(84, true, 1) == 24, "FD uplink");

// Cuts a message into frames with identifier `id`, fragment header sequence
// msg_seq mod 8. Returns the number of frames written to out[], or 0 (out
// untouched beyond max_frames) if len is 0, the message does not fit the
// variant, or max_frames is too small.
constexpr std::size_t Fragment(const std::uint8_t* msg, std::size_t len, std::uint32_t id, std::uint8_t msg_seq, bool fd,
                               CanFrame* out, std::size_t max_frames) {
  const std::size_t n = CanFragmentCount(len, fd);
  if (n == 0 || n > max_frames || msg == nullptr || out == nullptr) return 0;
  const std::size_t chunk = fd ? kCanFdChunk : kCanClassicChunk;
  for (std::size_t i = 0; i < n; ++i) {
    CanFrame& f = out[i];
    f = CanFrame{};
    f.id = id;
    f.fd = fd;
    f.len = static_cast<std::uint8_t>(CanFragmentLen(len, fd, i));
    f.data[0] = MakeCanHeader(msg_seq, i, i + 1 == n);
    const std::size_t begin = i * chunk;
    const std::size_t count = (len - begin) < chunk ? (len - begin) : chunk;
    for (std::size_t k = 0; k < count; ++k) f.data[1 + k] = msg[begin + k];
    // Padding (FD continuation) stays zero: CanFrame{} cleared it.
  }
  return n;
}

// Reassembles the frames of one identifier (the transport dispatches by id:
// one Reassembler per direction) into messages of expected_len bytes.
// Push is real-time safe. The message stays readable until the next Push.
class Reassembler {
 public:
  enum class Result : std::uint8_t { kIncomplete, kComplete, kRejected };

  // Counts per cause (PROTOCOL.md, "Reassembly"). A rejected frame
  // increments exactly one of the last four.
  struct Counters {
    std::uint64_t complete = 0;               // messages reassembled
    std::uint64_t dropped_incomplete = 0;     // messages abandoned before their last fragment
    std::uint64_t duplicate_fragments = 0;    // exact repeats of an accepted fragment, ignored
    std::uint64_t out_of_order_fragments = 0; // fragments that do not continue the message in progress
    std::uint64_t bad_header = 0;             // index beyond the message, or last flag inconsistent
    std::uint64_t wrong_length = 0;           // frame length (or FD padding) not as the mapping prescribes

    constexpr bool operator==(const Counters&) const = default;
  };

  // expected_len in 1..kCanReassemblyCapacity; otherwise valid() is false
  // and every frame is rejected as wrong_length.
  constexpr explicit Reassembler(std::size_t expected_len) : expected_len_(expected_len) {}

  constexpr bool valid() const { return expected_len_ > 0 && expected_len_ <= kCanReassemblyCapacity; }
  constexpr std::size_t expected_len() const { return expected_len_; }

  constexpr Result Push(const CanFrame& f) {
    if (!valid() || f.len == 0 || f.len > (f.fd ? kCanFdFrameLen : kCanClassicFrameLen)) {
      ++counters_.wrong_length;
      return Result::kRejected;
    }
    const std::uint8_t h = f.data[0];
    const std::uint8_t seq = CanHeaderSeq(h);
    const std::size_t index = CanHeaderIndex(h);
    const std::size_t n = CanFragmentCount(expected_len_, f.fd);
    if (index >= n || CanHeaderLast(h) != (index + 1 == n)) {
      ++counters_.bad_header;
      return Result::kRejected;
    }
    const std::size_t chunk = f.fd ? kCanFdChunk : kCanClassicChunk;
    const std::size_t begin = index * chunk;
    const std::size_t count = (expected_len_ - begin) < chunk ? (expected_len_ - begin) : chunk;
    if (f.len != CanFragmentLen(expected_len_, f.fd, index)) {
      ++counters_.wrong_length;
      return Result::kRejected;
    }
    for (std::size_t k = 1 + count; k < f.len; ++k) {
      if (f.data[k] != 0) {
        ++counters_.wrong_length;
        return Result::kRejected;
      }
    }

    // A repeat of a fragment already taken (of the message in progress or
    // of the one just completed): same seq, mode, earlier index, same bytes.
    if (has_seq_ && seq == seq_ && f.fd == fd_ && index < next_index_ && SameBytes(f, begin, count)) {
      ++counters_.duplicate_fragments;
      return Result::kIncomplete;
    }
    if (index == 0) {
      Abandon();
      active_ = true;
      has_seq_ = true;
      seq_ = seq;
      fd_ = f.fd;
      next_index_ = 0;
    } else if (!active_ || seq != seq_ || f.fd != fd_ || index != next_index_) {
      ++counters_.out_of_order_fragments;
      Abandon();
      has_seq_ = false;
      return Result::kRejected;
    }
    for (std::size_t k = 0; k < count; ++k) buf_[begin + k] = f.data[1 + k];
    next_index_ = index + 1;
    if (index + 1 == n) {
      active_ = false;  // has_seq_ stays: later repeats count as duplicates
      ++counters_.complete;
      return Result::kComplete;
    }
    return Result::kIncomplete;
  }

  // The last complete message (expected_len() bytes); meaningful right after
  // Push returned kComplete, until the next Push.
  constexpr const std::uint8_t* message() const { return buf_; }
  constexpr Counters counters() const { return counters_; }

 private:
  constexpr void Abandon() {
    if (active_) ++counters_.dropped_incomplete;
    active_ = false;
  }
  constexpr bool SameBytes(const CanFrame& f, std::size_t begin, std::size_t count) const {
    for (std::size_t k = 0; k < count; ++k) {
      if (buf_[begin + k] != f.data[1 + k]) return false;
    }
    return true;
  }

  std::size_t expected_len_;
  std::uint8_t buf_[kCanReassemblyCapacity] = {};
  bool active_ = false;       // a message is in progress
  bool has_seq_ = false;      // seq_/fd_/next_index_ describe the current or last message
  bool fd_ = false;
  std::uint8_t seq_ = 0;
  std::size_t next_index_ = 0;
  Counters counters_{};
};

}  // namespace xvert::link
