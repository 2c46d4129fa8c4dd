#include "log_thread.hpp"

#include <chrono>

namespace xvert::hil {

LogThread::LogThread(LogLines& lines, LatencyLogWriter& rows, std::FILE* log_stream)
    : lines_(lines), rows_(rows), log_stream_(log_stream), thread_([this] { Run(); }) {}

void LogThread::Stop() {
  if (!thread_.joinable()) return;
  uplink_done_.store(true, std::memory_order_release);
  thread_.join();
}

void LogThread::Run() {
  for (;;) {
    const bool finishing = uplink_done_.load(std::memory_order_acquire);
    const bool lines = lines_.WriteTo(log_stream_);
    const bool rows = rows_.WriteQueued(log_stream_);
    const bool any = lines || rows;
    if (finishing && !any) break;
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace xvert::hil
