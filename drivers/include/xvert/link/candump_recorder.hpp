// CandumpRecorder: the CAN frames a process sends and receives, written in
// `candump -l` format (candump_log.hpp) off the real-time path, so that
// can-utils (log2asc, log2long, canplayer) and xvert_can_replay read them.
//
// Two producers, one per direction (the sending and the receiving thread),
// each with its own fixed-size lock-free queue; a thread of the recorder's
// own drains both every 20 ms and merges them by time: each direction's
// stamps never go back, so everything up to the older of the two
// directions' newest stamps is written in its final order, however the
// producer threads are scheduled. A direction silent for 1 s (an FC that
// does not answer) holds the other back only to 100 ms behind now; only a
// producer stalled for over a second between stamping and pushing a frame
// could then put a line out of order. Push never blocks and never
// allocates: a full queue drops the frame from the log (counted).
// Times are pushed on CLOCK_MONOTONIC and written on CLOCK_REALTIME, as
// candump does (the offset is sampled when the lines are written).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "xvert/link/can_mapping.hpp"
#include "xvert/link/candump_log.hpp"
#include "xvert/rt/spsc_queue.hpp"

namespace xvert::link {

class CandumpRecorder {
 public:
  // Opens path for writing and starts the writer thread. iface is the
  // interface name written on every line. nullptr and a one-line *error on
  // failure.
  static std::unique_ptr<CandumpRecorder> Open(const std::string& path, const std::string& iface, std::string* error);
  ~CandumpRecorder();
  CandumpRecorder(const CandumpRecorder&) = delete;
  CandumpRecorder& operator=(const CandumpRecorder&) = delete;

  // Real-time safe. One thread each.
  void PushSent(const link::CanFrame& f, std::int64_t mono_ns) { Push(*tx_, f, mono_ns); }
  void PushReceived(const link::CanFrame& f, std::int64_t mono_ns) { Push(*rx_, f, mono_ns); }

  // Stops the writer after the producers stopped, writes everything, closes
  // the file. Idempotent.
  void Finish();

  std::uint64_t lines() const { return lines_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t failed() const { return failed_.load(std::memory_order_relaxed); }

 private:
  struct Item {
    link::CanFrame frame;
    std::int64_t mono_ns;
  };
  // Per direction: 16384 frames, about 3 s of one direction at 200 Hz in
  // classic frames (14 per downlink), far beyond a disk hiccup.
  using Queue = rt::SpscQueue<Item, 16384>;

  CandumpRecorder(std::FILE* f, const std::string& iface);
  void Push(Queue& q, const link::CanFrame& f, std::int64_t mono_ns) {
    if (!q.Push({f, mono_ns})) dropped_.fetch_add(1, std::memory_order_relaxed);
  }
  void Loop();

  std::FILE* file_;
  link::CandumpLogWriter writer_;
  std::unique_ptr<Queue> tx_, rx_;
  std::atomic<bool> done_{false};
  std::atomic<std::uint64_t> lines_{0}, dropped_{0}, failed_{0};
  std::thread thread_;
};

}  // namespace xvert::link
