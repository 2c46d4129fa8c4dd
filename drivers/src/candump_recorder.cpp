// candump log recording off the real-time path: see candump_recorder.hpp.
#include "xvert/link/candump_recorder.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <vector>

#include "xvert/rt/clock.hpp"

namespace xvert::link {

std::unique_ptr<CandumpRecorder> CandumpRecorder::Open(const std::string& path, const std::string& iface,
                                                       std::string* error) {
  if (iface.empty() || iface.size() > 16 || iface.find_first_of(" \t\n") != std::string::npos) {
    *error = "candump log " + path + ": interface name '" + iface + "' is empty, longer than 16 or has blanks";
    return nullptr;
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    *error = "candump log " + path + ": cannot open for writing: " + std::strerror(errno);
    return nullptr;
  }
  return std::unique_ptr<CandumpRecorder>(new CandumpRecorder(f, iface));
}

CandumpRecorder::CandumpRecorder(std::FILE* f, const std::string& iface)
    : file_(f), writer_(f, iface), tx_(std::make_unique<Queue>()), rx_(std::make_unique<Queue>()) {
  thread_ = std::thread([this] { Loop(); });
}

CandumpRecorder::~CandumpRecorder() { Finish(); }

void CandumpRecorder::Finish() {
  if (thread_.joinable()) {
    done_.store(true, std::memory_order_release);
    thread_.join();
  }
  if (file_ != nullptr) {
    if (std::fclose(file_) != 0) failed_.fetch_add(1, std::memory_order_relaxed);
    file_ = nullptr;
  }
}

void CandumpRecorder::Loop() {
  // Merge of two time-ordered streams. Each producer's stamps never go
  // back, so every frame of a direction stamped at or before the last one
  // popped from it has been seen: up to the older of the two directions'
  // last stamps, the order is final. A direction that has pushed nothing
  // for kIdleNs is taken to be silent (an FC that does not answer, a link
  // that only sends): its next frame will be stamped about when it is
  // pushed, so it holds the other back only to kWindowNs behind now.
  constexpr std::int64_t kWindowNs = 100'000'000;
  constexpr std::int64_t kIdleNs = 1'000'000'000;
  struct Direction {
    Queue* queue;
    std::int64_t last_stamp_ns = INT64_MIN;  // newest stamp popped
    std::int64_t last_pop_ns;                // when something was last popped
  };
  const std::int64_t start = rt::MonotonicNs();
  Direction dirs[2] = {{tx_.get(), INT64_MIN, start}, {rx_.get(), INT64_MIN, start}};
  std::vector<Item> pending;
  pending.reserve(8192);
  for (;;) {
    // Read the flag first: once it is seen set, the producers have stopped,
    // so the drain below takes the last of their frames.
    const bool finishing = done_.load(std::memory_order_acquire);
    const std::int64_t mono = rt::MonotonicNs();
    std::int64_t horizon = INT64_MAX;
    for (Direction& d : dirs) {
      Item it;
      bool popped = false;
      while (d.queue->Pop(&it)) {
        pending.push_back(it);
        d.last_stamp_ns = std::max(d.last_stamp_ns, it.mono_ns);
        popped = true;
      }
      if (popped) d.last_pop_ns = mono;
      const bool silent = mono - d.last_pop_ns > kIdleNs;
      horizon = std::min(horizon, silent ? mono - kWindowNs : d.last_stamp_ns);
    }
    if (finishing) horizon = INT64_MAX;
    std::stable_sort(pending.begin(), pending.end(), [](const Item& a, const Item& b) { return a.mono_ns < b.mono_ns; });
    const std::int64_t to_real = rt::RealtimeNs() - rt::MonotonicNs();
    std::size_t n = 0;
    while (n < pending.size() && pending[n].mono_ns <= horizon) {
      const Item& p = pending[n++];
      (writer_.Write(p.frame, p.mono_ns + to_real) ? lines_ : failed_).fetch_add(1, std::memory_order_relaxed);
    }
    pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(n));
    if (n > 0 && std::fflush(file_) != 0) failed_.fetch_add(1, std::memory_order_relaxed);
    if (finishing) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace xvert::link
