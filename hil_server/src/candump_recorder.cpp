// candump log recording off the real-time path: see candump_recorder.hpp.
#include "xvert/hil/candump_recorder.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <vector>

#include "xvert/rt/clock.hpp"

namespace xvert::hil {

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
  constexpr std::int64_t kWindowNs = 100'000'000;
  std::vector<Item> pending;
  pending.reserve(8192);
  for (;;) {
    // Read the flag first: once it is seen set, the producers have stopped,
    // so the drain below takes the last of their frames.
    const bool finishing = done_.load(std::memory_order_acquire);
    Item it;
    while (tx_->Pop(&it)) pending.push_back(it);
    while (rx_->Pop(&it)) pending.push_back(it);
    std::stable_sort(pending.begin(), pending.end(), [](const Item& a, const Item& b) { return a.mono_ns < b.mono_ns; });
    const std::int64_t mono = rt::MonotonicNs();
    const std::int64_t to_real = rt::RealtimeNs() - mono;
    const std::int64_t horizon = finishing ? INT64_MAX : mono - kWindowNs;
    std::size_t n = 0;
    while (n < pending.size() && pending[n].mono_ns < horizon) {
      const Item& p = pending[n++];
      (writer_.Write(p.frame, p.mono_ns + to_real) ? lines_ : failed_).fetch_add(1, std::memory_order_relaxed);
    }
    pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(n));
    if (n > 0 && std::fflush(file_) != 0) failed_.fetch_add(1, std::memory_order_relaxed);
    if (finishing) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace xvert::hil
