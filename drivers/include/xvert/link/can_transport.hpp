// A raw SocketCAN socket for the FC link: classic CAN or CAN FD frames,
// kernel receive timestamps, and a filter that admits only the rig's two
// identifiers (drivers/CAN_MAPPING.md). Messages are fragmented and
// reassembled by can_mapping.hpp; this class moves frames.
//
// Kernels without CAN (no vcan, AF_CAN unsupported, as on the development
// machines of this project) make Open() fail with a one-line reason, which the
// tests report as a skip.
#pragma once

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
  // the read.
  bool Receive(CanFrame* f, std::int64_t* rx_mono_ns);
  bool WaitReadable(std::int64_t timeout_ns);
  int fd() const { return fd_; }

  struct Counters {
    std::uint64_t sent = 0, send_failed = 0, received = 0, receive_errors = 0;
  };
  Counters counters() const { return counters_; }

 private:
  explicit CanTransport(int fd, const CanConfig& c) : fd_(fd), cfg_(c) {}
  int fd_ = -1;
  CanConfig cfg_;
  Counters counters_;
};

// Whether this kernel offers AF_CAN at all (a socket can be created), and if
// not, why.
bool CanSocketsAvailable(std::string* why);

}  // namespace xvert::link
