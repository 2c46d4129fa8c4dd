// The server's log lines (bad input, reboots, new runs): formatted on the
// uplink thread, printf-style into a fixed LogLine, and queued for the log
// thread, which writes them to the log stream (ServerOptions::log_stream):
// never written by a real-time thread. A full queue drops the line, counted.
//
// Threads: Printf on one producer thread (the uplink thread), dropped() on
// it too (or after); WriteTo on one consumer thread (the log thread);
// written() on any. Printf never allocates and makes no system call.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>

#include "xvert/rt/spsc_queue.hpp"

namespace xvert::hil {

// A log line, formatted on a real-time thread and written by the log thread.
struct LogLine {
  char text[240];
};

class LogLines {
 public:
  LogLines() : q_(std::make_unique<rt::SpscQueue<LogLine, 256>>()) {}

  template <typename... Args>
  void Printf(const char* fmt, Args... args) {
    LogLine l;
    std::snprintf(l.text, sizeof l.text, fmt, args...);
    if (!q_->Push(l)) ++dropped_;
  }
  std::uint64_t dropped() const { return dropped_; }

  // Writes every queued line to out, one a line, and flushes it if it
  // wrote any. True when it wrote any.
  bool WriteTo(std::FILE* out);
  std::uint64_t written() const { return written_.load(std::memory_order_relaxed); }

 private:
  std::unique_ptr<rt::SpscQueue<LogLine, 256>> q_;
  std::uint64_t dropped_ = 0;
  std::atomic<std::uint64_t> written_{0};
};

}  // namespace xvert::hil
