#include "rejection_log.hpp"

namespace xvert::hil {

const char* RejectionLog::ReasonName(std::size_t reason) {
  if (reason == kReasonWrongRun) return "wrong run";
  if (reason == kReasonUnknown) return "unknown";
  return link::ToString(static_cast<link::DecodeError>(reason));
}

void RejectionLog::NoteNewSources(FcLink& fc) {
  FcLink::RejectNote note;
  while (fc.TakeRejectNote(&note)) {
    if (note.overflow)
      lines_.Printf("[hil] dropped %zu-byte uplink from %s: rejected source (expected %s); more than %zu sources "
                    "rejected: further new sources counted, not logged",
                    note.wire_len, note.source, note.expected, link::UdpTransport::kRememberedRejects);
    else
      lines_.Printf("[hil] dropped %zu-byte uplink from %s: rejected source (expected %s); further datagrams from it "
                    "counted, not logged",
                    note.wire_len, note.source, note.expected);
  }
}

}  // namespace xvert::hil
