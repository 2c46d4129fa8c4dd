// Bad input's log lines (drivers/PROTOCOL.md, "What each side does on every
// error", names the reasons): every rejection names its reason and its
// source, with the message's true size.
//
//   Note              the first kLoggedPerReason rejections of each reason
//                     (every link::DecodeError, then wrong run, unknown;
//                     across runs) are logged, then one note says that
//                     further ones are not (they are counted)
//   NoteNewSources    each newly seen rejected source once (the transport
//                     remembers which it saw)
//
// Threads: the uplink thread only. Real-time safe (LogLines).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "log_lines.hpp"
#include "xvert/hil/fc_link.hpp"
#include "xvert/link/protocol.hpp"

namespace xvert::hil {

class RejectionLog {
 public:
  static constexpr std::uint64_t kLoggedPerReason = 5;
  // The reasons: every DecodeError, then these.
  static constexpr std::size_t kReasonWrongRun = link::kDecodeErrorCount;
  static constexpr std::size_t kReasonUnknown = link::kDecodeErrorCount + 1;
  static constexpr std::size_t kReasonCount = link::kDecodeErrorCount + 2;
  static const char* ReasonName(std::size_t reason);

  explicit RejectionLog(LogLines& lines) : lines_(lines) {}

  template <typename... Args>
  void Note(std::size_t reason, const char* fmt, Args... args) {
    const std::uint64_t n = ++seen_[reason];
    if (n > kLoggedPerReason) return;
    lines_.Printf(fmt, args...);
    if (n == kLoggedPerReason)
      lines_.Printf("[hil] further %s rejections not logged (counted in the report)", ReasonName(reason));
  }

  void NoteNewSources(FcLink& fc);

 private:
  LogLines& lines_;
  std::array<std::uint64_t, kReasonCount> seen_{};  // rejections so far, by reason
};

}  // namespace xvert::hil
