// COBS framing (Consistent Overhead Byte Stuffing; Cheshire and Baker, IEEE/ACM
// Transactions on Networking 7(2), 1999) of FC-link messages over a byte
// stream: the processor-in-the-loop bench's UART (controllers/pil), where no
// datagram boundary exists.
//
// A frame on the wire is COBS(message) followed by one 0x00 delimiter; the
// encoded bytes contain no 0x00, so a receiver finds frame boundaries by the
// delimiter alone and resynchronises after any damage at the next 0x00.
// COBS replaces every zero of the message by the distance to the next one:
// code byte k (1..255) = k - 1 data bytes follow, then a zero unless k = 255
// or the frame ends. Overhead: at most one byte per 254 message bytes, plus
// the code byte and the delimiter (FC-link messages: 96 and 84 bytes, frames
// of at most 98 bytes).
//
// What the framing checks (CobsDecode refuses): an empty frame, a code byte
// 0 (a zero inside a frame), a code byte running past the frame's end, an
// output larger than the caller's buffer. What it cannot check: a damaged
// byte that leaves the structure valid. The FC-link messages carry a CRC-32
// (drivers/PROTOCOL.md, "CRC"), and the message decoders refuse those.
//
// Portable, as protocol.hpp: header-only, no heap, no exceptions, no OS
// calls; constexpr.
#pragma once

#include <cstddef>
#include <cstdint>

namespace xvert::link {

inline constexpr std::uint8_t kCobsDelimiter = 0x00;

// The largest COBS encoding of n message bytes (without the delimiter).
constexpr std::size_t CobsMaxEncodedSize(std::size_t n) { return n + n / 254 + 1; }

// Encodes in[0..n) into out (capacity cap), without the delimiter. Returns
// the encoded length, or 0 if cap is too small (n = 0 encodes as one byte).
constexpr std::size_t CobsEncode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap) {
  if (cap < CobsMaxEncodedSize(n)) return 0;
  std::size_t code_at = 0;  // where the current block's code byte goes
  std::size_t o = 1;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
      continue;
    }
    out[o++] = in[i];
    if (++code == 0xFF) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
    }
  }
  out[code_at] = code;
  return o;
}

// Decodes one frame in[0..n) (without its delimiter) into out (capacity
// cap). Returns the message length, or -1 if the frame is malformed or the
// message does not fit.
constexpr long CobsDecode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap) {
  if (n == 0) return -1;
  std::size_t i = 0;
  std::size_t o = 0;
  while (i < n) {
    const std::uint8_t code = in[i++];
    if (code == 0) return -1;
    const std::size_t run = static_cast<std::size_t>(code) - 1;
    if (run > n - i) return -1;
    if (run > cap - o) return -1;
    for (std::size_t k = 0; k < run; ++k) {
      if (in[i] == 0) return -1;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < n) {
      if (o >= cap) return -1;
      out[o++] = 0;
    }
  }
  return static_cast<long>(o);
}

// Collects a byte stream into frames, one byte at a time (a UART's receive
// loop). Push returns true when b was a delimiter closing a non-empty frame:
// frame()/size() then hold its encoded bytes until the next Push. A frame
// longer than N bytes is discarded whole (counted in overruns) and the
// collector waits for the next delimiter.
template <std::size_t N>
class CobsFrameCollector {
 public:
  constexpr bool Push(std::uint8_t b) {
    if (done_) {
      len_ = 0;
      done_ = false;
    }
    if (b == kCobsDelimiter) {
      if (overrun_) {
        overrun_ = false;
        len_ = 0;
        return false;
      }
      if (len_ == 0) return false;  // back-to-back delimiters: nothing to report
      done_ = true;
      return true;
    }
    if (overrun_) return false;
    if (len_ == N) {
      overrun_ = true;
      ++overruns_;
      return false;
    }
    buf_[len_++] = b;
    return false;
  }
  constexpr const std::uint8_t* frame() const { return buf_; }
  constexpr std::size_t size() const { return len_; }
  constexpr std::uint32_t overruns() const { return overruns_; }

 private:
  std::uint8_t buf_[N] = {};
  std::size_t len_ = 0;
  bool done_ = false;
  bool overrun_ = false;
  std::uint32_t overruns_ = 0;
};

}  // namespace xvert::link
