// The latency log (ServerOptions::latency_log_path): one CSV row per
// exchange, pushed by the uplink thread, written by the log thread.
//
// The file: one comment line of metadata, then the header (readers that
// take '#' as a comment, e.g. pandas' comment='#', skip the first); every
// rotated file (latency_log_max_bytes, _max_age_s, _keep: rt::RotatingFile)
// starts with both:
//   # xvert latency log v1; rig R; partition P; rate_hz F; late_ms F; lost_ms F
//   run_id,seq,send_ns,rx_ns,rtt_ns,fc_ns,network_ns,class,out_of_order,boot_id,kernel_timestamp
// class is a ReplyClass's name, or "lost" for a frame without a reply (its
// send_ns, rx_ns and the times 0).
//
// Nothing is lost without a count: a full queue (a stalled disk) drops the
// row (dropped), a failed write (a full disk) is undone and counted by the
// file; the first such failure is said once, live, on the log stream.
//
// Threads: Push and dropped() on the uplink thread; WriteQueued on the log
// thread; rows() and rotations() on any; Close after the log thread ended.
// Push never allocates and makes no system call.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "xvert/hil/server.hpp"
#include "xvert/rt/rotating_file.hpp"
#include "xvert/rt/spsc_queue.hpp"

namespace xvert::hil {

// Uplink thread -> log thread: one exchange.
struct LatencyRow {
  static constexpr std::uint8_t kLostClass = 0xff;

  std::uint32_t run_id;
  std::uint32_t seq;
  std::int64_t send_ns;
  std::int64_t rx_ns;  // 0 when lost
  std::int64_t rtt_ns;
  std::int64_t fc_ns;
  std::int64_t network_ns;
  std::uint32_t boot_id;
  std::uint8_t cls;    // ReplyClass, or kLostClass
  bool out_of_order;
  bool kernel_timestamp;
};

class LatencyLogWriter {
 public:
  LatencyLogWriter() : q_(std::make_unique<rt::SpscQueue<LatencyRow, 16384>>()) {}

  // Opens the log with its two first lines; nothing (true) when
  // o.latency_log_path is empty. False, with the reason, when it cannot.
  bool Open(const ServerOptions& o, std::string* error);

  void Push(const LatencyRow& r) {
    if (!q_->Push(r)) ++dropped_;
  }
  std::uint64_t dropped() const { return dropped_; }

  // Writes every queued row (none, but still taken, when no log is open).
  // True when it took any.
  bool WriteQueued(std::FILE* log_stream);
  std::uint64_t rows() const { return rows_.load(std::memory_order_relaxed); }
  std::uint64_t rotations() const { return rotations_.load(std::memory_order_relaxed); }

  // The file's counts into r (log_rows, log_rotations, log_write_lost,
  // log_rows_on_disk, log_write_error), then closes it.
  void Close(ServerResult* r);

 private:
  rt::RotatingFile file_;
  std::unique_ptr<rt::SpscQueue<LatencyRow, 16384>> q_;
  std::uint64_t dropped_ = 0;
  std::atomic<std::uint64_t> rows_{0}, rotations_{0};
};

}  // namespace xvert::hil
