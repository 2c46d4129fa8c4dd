// A raw SocketCAN socket for the FC link: classic CAN or CAN FD frames,
// kernel receive timestamps, and a filter that admits only the rig's two
// identifiers (drivers/PROTOCOL.md, "CAN mapping"). Messages are fragmented
// and reassembled by can_mapping.hpp; this class moves frames.
//
// Receive timestamps: SO_TIMESTAMPNS stamps (CLOCK_REALTIME) moved onto
// CLOCK_MONOTONIC with the offset sampled right after recvmsg, as the UDP
// transport does (udp_transport.hpp has the error analysis).
//
// Real-time safety and threads: Send, Receive and WaitReadable never
// allocate and never block (WaitReadable for at most its timeout). One
// thread may Receive while another Sends; the counters are relaxed atomics.
//
// Kernels without CAN (no vcan, AF_CAN unsupported, as on the development
// machines of this project) make Open() fail with a one-line reason, which the
// tests report as a skip.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "xvert/link/can_mapping.hpp"

namespace xvert::link {

struct CanConfig {
  std::string interface = "vcan0";
  std::uint32_t base_id = 0x120;  // even: base + 0 downlink, base + 1 uplink
  bool fd = false;                // CAN FD frames (the interface must support them)
  bool kernel_timestamps = true;  // SO_TIMESTAMPNS
};

class CanTransport {
 public:
  static std::unique_ptr<CanTransport> Open(const CanConfig& c, std::string* error);
  ~CanTransport();
  CanTransport(const CanTransport&) = delete;
  CanTransport& operator=(const CanTransport&) = delete;

  // Non-blocking; false (counted) when the socket would block or fails.
  bool Send(const CanFrame& f);
  // One frame of the rig's identifiers, if one is waiting. rx_mono_ns: the
  // kernel's receive stamp converted to CLOCK_MONOTONIC, else the time of
  // the read; kernel_timestamp (if not null) says which.
  bool Receive(CanFrame* f, std::int64_t* rx_mono_ns, bool* kernel_timestamp = nullptr);
  bool WaitReadable(std::int64_t timeout_ns);
  int fd() const { return fd_; }

  struct Counters {
    std::uint64_t sent = 0, send_failed = 0, received = 0, receive_errors = 0;
  };
  Counters counters() const {
    return {sent_.load(std::memory_order_relaxed), send_failed_.load(std::memory_order_relaxed),
            received_.load(std::memory_order_relaxed), receive_errors_.load(std::memory_order_relaxed)};
  }
  // errno of the latest failed send (0 if none): ENOBUFS when the
  // interface's queue is full (txqueuelen too short for a burst of frames).
  int last_send_errno() const { return last_send_errno_.load(std::memory_order_relaxed); }

 private:
  explicit CanTransport(int fd, const CanConfig& c) : fd_(fd), cfg_(c) {}
  int fd_ = -1;
  CanConfig cfg_;
  std::atomic<std::uint64_t> sent_{0}, send_failed_{0}, received_{0}, receive_errors_{0};
  std::atomic<int> last_send_errno_{0};
};

// Whether this kernel offers AF_CAN at all (a socket can be created), and if
// not, why.
bool CanSocketsAvailable(std::string* why);

}  // namespace xvert::link
