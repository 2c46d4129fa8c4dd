#include "xvert/hil/link_monitor.hpp"

#include <cstdlib>
#include <initializer_list>

namespace xvert::hil {

const char* ToString(ReplyClass c) {
  switch (c) {
    case ReplyClass::kOnTime: return "on_time";
    case ReplyClass::kLate: return "late";
    case ReplyClass::kDuplicate: return "duplicate";
    case ReplyClass::kAfterLoss: return "after_loss";
    case ReplyClass::kUnknown: return "unknown";
  }
  return "?";
}

void LinkMonitor::Retire(Slot& s) {
  // A frame pushed out of the window unanswered is lost.
  if (s.state == State::kOutstanding) {
    ++counters_.lost;
    --counters_.outstanding;
  }
  s.state = State::kFree;
}

void LinkMonitor::SkipSettled() {
  for (std::uint32_t* cursor : {&expire_cursor_, &overdue_cursor_}) {
    while (*cursor != next_seq_) {
      const Slot& s = SlotOf(*cursor);
      if (s.seq != *cursor || (s.state != State::kAnswered && s.state != State::kLost)) break;
      ++*cursor;
    }
  }
}

void LinkMonitor::OnSent(std::uint32_t seq, std::int64_t send_ns) {
  if (!have_sent_) {
    have_sent_ = true;
    expire_cursor_ = overdue_cursor_ = seq;
  } else if (static_cast<std::uint32_t>(seq - expire_cursor_) >= kWindow) {
    // A gap of more than a window: every frame still outstanding before the
    // new window can no longer be answered. Declare them lost now, then move
    // the cursor.
    for (Slot& old : ring_) {
      if (old.state == State::kOutstanding && static_cast<std::uint32_t>(seq - old.seq) >= kWindow) {
        old.state = State::kLost;
        ++counters_.lost;
        --counters_.outstanding;
      }
    }
    expire_cursor_ = seq - static_cast<std::uint32_t>(kWindow - 1);
    if (static_cast<std::uint32_t>(seq - overdue_cursor_) >= kWindow) overdue_cursor_ = expire_cursor_;
  }
  next_seq_ = seq + 1;
  Slot& s = SlotOf(seq);
  Retire(s);
  s.seq = seq;
  s.send_ns = send_ns;
  s.state = State::kOutstanding;
  ++counters_.frames_sent;
  ++counters_.outstanding;
}

LinkMonitor::Result LinkMonitor::OnReply(const link::Uplink& u, std::int64_t rx_ns) {
  Result r;
  // Reboot: a new boot id, or the loop counter going back on the same one.
  // Only a reply newer than every one answered can show the counter going
  // back: a reordered or duplicated reply carries an older counter by nature.
  const bool newest = !have_answered_ || !SeqBefore(u.echo_seq, newest_answered_);
  const bool new_boot = boot_id_ != 0 && u.boot_id != boot_id_;
  const bool counter_back = boot_id_ != 0 && !new_boot && newest && u.echo_seq != newest_answered_ &&
                            u.loop_counter < last_loop_counter_;
  if (new_boot || counter_back) {
    ++counters_.reboots;
    r.reboot = true;
  }
  if (new_boot || counter_back || boot_id_ == 0 || u.loop_counter > last_loop_counter_) {
    boot_id_ = u.boot_id;
    last_loop_counter_ = u.loop_counter;
  }

  Slot& s = SlotOf(u.echo_seq);
  if (s.state == State::kFree || s.seq != u.echo_seq) {
    ++counters_.unknown;
    r.cls = ReplyClass::kUnknown;
    return r;
  }
  if (s.state == State::kAnswered) {
    ++counters_.duplicate;
    r.cls = ReplyClass::kDuplicate;
    return r;
  }
  if (s.state == State::kLost) {
    ++counters_.after_loss;
    r.cls = ReplyClass::kAfterLoss;
    return r;
  }

  // First reply for an outstanding frame.
  r.first = true;
  r.rtt_ns = rx_ns - s.send_ns;
  r.fc_ns = static_cast<std::int64_t>(u.fc_proc_ns);
  r.network_ns = r.rtt_ns - r.fc_ns;
  rtt_.Record(r.rtt_ns);
  fc_.Record(r.fc_ns);
  network_.Record(r.network_ns);
  // RFC 3550 6.4.1: the transit time of a reply is its RTT here (sender and
  // receiver share the server's clock).
  if (have_transit_) {
    const double d = static_cast<double>(std::llabs(r.rtt_ns - last_transit_ns_));
    jitter_ns_ += (d - jitter_ns_) / 16.0;
  }
  have_transit_ = true;
  last_transit_ns_ = r.rtt_ns;

  if (r.rtt_ns <= cfg_.late_after_ns) {
    r.cls = ReplyClass::kOnTime;
    ++counters_.on_time;
  } else {
    r.cls = ReplyClass::kLate;
    ++counters_.late;
  }
  if (have_answered_ && SeqBefore(u.echo_seq, newest_answered_)) {
    r.out_of_order = true;
    ++counters_.out_of_order;
  } else {
    newest_answered_ = u.echo_seq;
    have_answered_ = true;
  }
  s.state = State::kAnswered;
  --counters_.outstanding;
  SkipSettled();
  return r;
}

}  // namespace xvert::hil
