// The log thread: writes the queued log lines to the log stream and the
// queued latency-log rows to their file, both pushed by the uplink thread;
// every 20 ms when there was nothing to write. It is made before the link
// threads enter their scheduling, and stays SCHED_OTHER: the real-time
// threads never write a file.
//
// Stop(), once the uplink thread pushes no more: the thread writes what is
// left, and is joined.
#pragma once

#include <atomic>
#include <cstdio>
#include <thread>

#include "latency_log_writer.hpp"
#include "log_lines.hpp"

namespace xvert::hil {

class LogThread {
 public:
  // Starts the thread.
  LogThread(LogLines& lines, LatencyLogWriter& rows, std::FILE* log_stream);
  ~LogThread() { Stop(); }
  LogThread(const LogThread&) = delete;
  LogThread& operator=(const LogThread&) = delete;

  void Stop();

 private:
  void Run();

  LogLines& lines_;
  LatencyLogWriter& rows_;
  std::FILE* const log_stream_;
  std::atomic<bool> uplink_done_{false};  // no more log lines after this
  std::thread thread_;
};

}  // namespace xvert::hil
