// What the HIL server measures on every exchange with the flight
// controller, as a pure class (no sockets, no clocks: times are passed in),
// so that the classification is exact and testable in synthetic time.
//
// For each downlink frame sent (OnSent) and each uplink reply (OnReply):
//   RTT      = reply receive time - downlink send time (server clock)
//   FC time  = fc_proc_ns reported by the FC (its receive-to-send time)
//   network  = RTT - FC time
//   jitter   = RFC 3550 interarrival jitter of the RTT: J += (|D| - J) / 16,
//              D the difference of consecutive replies' transit times
// and classifies the reply:
//   on time      first reply for its frame, within `late_after_ns` of the
//                send (by then the simulator's next step has begun)
//   late         first reply, after late_after_ns but before lost_after_ns
//   duplicate    a second (third...) reply for a frame already answered
//   out of order first reply for a frame older than the newest answered one
//                (it still counts as answered: on time or late as well)
//   after loss   a reply for a frame already declared lost (counted, ignored)
//   unknown      a reply for a frame never sent in this run (counted, ignored)
// A frame without any reply lost_after_ns after it was sent is lost
// (Expire). The FC's boot_id changing, or its loop counter going back,
// is a reboot: counted, and the monitor resynchronises on the new boot.
//
// Every frame sent ends in exactly one of: answered on time, answered late,
// lost (or still outstanding at the end). Fixed memory: a ring of the last
// kWindow frames; a frame that falls out of the ring unanswered is lost.
#pragma once

#include <array>
#include <cstdint>

#include "xvert/link/protocol.hpp"
#include "xvert/rt/latency_histogram.hpp"

namespace xvert::hil {

enum class ReplyClass : std::uint8_t { kOnTime, kLate, kDuplicate, kAfterLoss, kUnknown };
const char* ToString(ReplyClass c);

struct LinkMonitorConfig {
  std::int64_t late_after_ns = 5'000'000;   // one simulator period
  std::int64_t lost_after_ns = 100'000'000; // no reply by then: lost
};

struct LinkCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t on_time = 0;
  std::uint64_t late = 0;
  std::uint64_t lost = 0;
  std::uint64_t duplicate = 0;
  std::uint64_t out_of_order = 0;  // also counted in on_time or late
  std::uint64_t after_loss = 0;
  std::uint64_t unknown = 0;
  std::uint64_t reboots = 0;
  std::uint64_t outstanding = 0;   // sent, neither answered nor lost yet

  // Sums the counters of several runs (a new simulator run restarts the
  // monitor).
  LinkCounters& operator+=(const LinkCounters& c) {
    frames_sent += c.frames_sent;
    on_time += c.on_time;
    late += c.late;
    lost += c.lost;
    duplicate += c.duplicate;
    out_of_order += c.out_of_order;
    after_loss += c.after_loss;
    unknown += c.unknown;
    reboots += c.reboots;
    outstanding += c.outstanding;
    return *this;
  }
};

class LinkMonitor {
 public:
  static constexpr std::size_t kWindow = 4096;

  explicit LinkMonitor(const LinkMonitorConfig& c = LinkMonitorConfig()) : cfg_(c) {}

  // A downlink frame went out at send_ns.
  void OnSent(std::uint32_t seq, std::int64_t send_ns);

  struct Result {
    ReplyClass cls = ReplyClass::kUnknown;
    bool out_of_order = false;
    bool reboot = false;       // this reply showed a new boot
    bool first = false;        // the frame's first reply: worth forwarding
    std::int64_t rtt_ns = 0;
    std::int64_t fc_ns = 0;
    std::int64_t network_ns = 0;
  };
  Result OnReply(const link::Uplink& u, std::int64_t rx_ns);

  // Declares lost every frame unanswered lost_after_ns after its send;
  // calls on_lost(seq) for each. Returns how many.
  template <typename F>
  int Expire(std::int64_t now_ns, F&& on_lost);

  // Calls on_overdue(seq) once for every frame still unanswered
  // late_after_ns after its send: the moment the simulator's next period
  // has begun without its command, which is when a missing-reply policy
  // must act (not at the loss threshold, 20 periods later). It changes no
  // classification: a reply that comes later is still late (or the frame
  // lost). Returns how many.
  template <typename F>
  int Overdue(std::int64_t now_ns, F&& on_overdue);
  // The earliest time at which Overdue has a frame sent so far to report
  // (INT64_MAX: none).
  std::int64_t NextOverdueNs() const;

  // The earliest time at which Expire can declare a frame sent so far lost
  // (INT64_MAX: none is outstanding), so that a caller can sleep until then:
  // in the future right after an Expire(now), <= now when Expire has work.
  std::int64_t NextExpiryNs() const;
  const LinkCounters& counters() const { return counters_; }
  double jitter_ns() const { return jitter_ns_; }
  const rt::LatencyHistogram& rtt() const { return rtt_; }
  const rt::LatencyHistogram& fc_time() const { return fc_; }
  const rt::LatencyHistogram& network() const { return network_; }
  std::uint32_t boot_id() const { return boot_id_; }

 private:
  enum class State : std::uint8_t { kFree, kOutstanding, kAnswered, kLost };
  struct Slot {
    std::uint32_t seq = 0;
    std::int64_t send_ns = 0;
    State state = State::kFree;
  };
  Slot& SlotOf(std::uint32_t seq) { return ring_[seq % kWindow]; }
  void Retire(Slot& s);
  // Moves both cursors past the frames already answered or lost: neither
  // can become overdue or lost again, so no deadline waits on them. Without
  // it the next deadline was an answered frame's, one period or twenty after
  // its send: a timer on the frame grid, firing as the next frame came in.
  void SkipSettled();

  LinkMonitorConfig cfg_;
  std::array<Slot, kWindow> ring_{};
  LinkCounters counters_;
  bool have_answered_ = false;
  std::uint32_t newest_answered_ = 0;
  // Frames are sent in sequence order, so expiry walks them in that order
  // from a cursor: O(1) per frame. Each cursor rests on the oldest frame
  // still outstanding (SkipSettled), or one past the newest sent.
  bool have_sent_ = false;
  std::uint32_t expire_cursor_ = 0;  // oldest frame not yet past expiry
  std::uint32_t overdue_cursor_ = 0; // oldest frame not yet past late_after_ns
  std::uint32_t next_seq_ = 0;       // one past the newest frame sent
  bool have_transit_ = false;
  std::int64_t last_transit_ns_ = 0;
  double jitter_ns_ = 0.0;
  std::uint32_t boot_id_ = 0;
  std::uint32_t last_loop_counter_ = 0;
  rt::LatencyHistogram rtt_, fc_, network_;
};

inline std::int64_t LinkMonitor::NextExpiryNs() const {
  if (!have_sent_ || expire_cursor_ == next_seq_) return INT64_MAX;
  const Slot& s = ring_[expire_cursor_ % kWindow];
  // A slot that Expire would step over (reused, or free): due at once.
  if (s.seq != expire_cursor_ || s.state == State::kFree) return INT64_MIN;
  return s.send_ns + cfg_.lost_after_ns;
}

// Sequence arithmetic modulo 2^32: true when a is before b.
constexpr bool SeqBefore(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b) < 0; }

inline std::int64_t LinkMonitor::NextOverdueNs() const {
  if (!have_sent_ || overdue_cursor_ == next_seq_) return INT64_MAX;
  const Slot& s = ring_[overdue_cursor_ % kWindow];
  if (s.seq != overdue_cursor_ || s.state == State::kFree) return INT64_MIN;
  return s.send_ns + cfg_.late_after_ns;
}

template <typename F>
int LinkMonitor::Overdue(std::int64_t now_ns, F&& on_overdue) {
  int n = 0;
  while (have_sent_ && overdue_cursor_ != next_seq_) {
    const Slot& s = SlotOf(overdue_cursor_);
    if (s.seq == overdue_cursor_ && s.state != State::kFree && now_ns - s.send_ns < cfg_.late_after_ns) break;
    if (s.seq == overdue_cursor_ && s.state == State::kOutstanding) {
      on_overdue(s.seq);
      ++n;
    }
    ++overdue_cursor_;
  }
  SkipSettled();
  return n;
}

template <typename F>
int LinkMonitor::Expire(std::int64_t now_ns, F&& on_lost) {
  int n = 0;
  while (have_sent_ && expire_cursor_ != next_seq_) {
    Slot& s = SlotOf(expire_cursor_);
    if (s.seq == expire_cursor_ && s.state != State::kFree && now_ns - s.send_ns < cfg_.lost_after_ns) break;
    if (s.seq == expire_cursor_ && s.state == State::kOutstanding) {
      s.state = State::kLost;
      ++counters_.lost;
      --counters_.outstanding;
      on_lost(s.seq);
      ++n;
    }
    ++expire_cursor_;
  }
  SkipSettled();
  return n;
}

}  // namespace xvert::hil
