// The ActuatorCommands to the simulator: the FC's (a frame's first reply)
// and the missing-reply policy's failsafe. Each names its frame (run_id,
// frame_seq), carries that frame's simulator send time (frame_send_mono_ns,
// from the frames sent of the last LinkMonitor::kWindow; 0 when it fell
// out), its elevons and throttles both per side and as the mixer's sums and
// differences:
//   delta_a = (delta_right - delta_left) / 2    delta_e = (delta_right + delta_left) / 2
//   tau_r   = (tau_right - tau_left) / 2        tau_t   = (tau_right + tau_left) / 2
// and send_mono_ns, stamped just before the write.
//
// The sample is made once and reused: constructing a generated type
// re-registers every type object of the IDL (fastddsgen 2.x puts
// registerxvert_msgsTypes() in each constructor), map look-ups by string
// that cost more than the write itself.
//
// Threads: the uplink thread only.
#pragma once

#include <array>
#include <cstdint>

#include "xvert/dds/participant.hpp"
#include "xvert/hil/link_monitor.hpp"
#include "xvert_msgs.h"

namespace xvert::hil {

class CommandPublisher {
 public:
  explicit CommandPublisher(dds::Writer<msg::ActuatorCommand>& writer) : writer_(writer) {}

  // Frame seq went out; the simulator sent it at frame_mono_ns.
  void OnFrameSent(std::uint32_t seq, std::int64_t frame_mono_ns) {
    frame_mono_[seq % LinkMonitor::kWindow] = frame_mono_ns;
    frame_mono_seq_[seq % LinkMonitor::kWindow] = seq;
  }

  void Publish(std::uint32_t run_id, std::uint32_t seq, msg::CommandSource src, float delta_right_rad,
               float delta_left_rad, float tau_right, float tau_left);
  std::uint64_t published() const { return published_; }  // writes that succeeded

 private:
  dds::Writer<msg::ActuatorCommand>& writer_;
  msg::ActuatorCommand command_;
  std::array<std::int64_t, LinkMonitor::kWindow> frame_mono_{};
  std::array<std::uint32_t, LinkMonitor::kWindow> frame_mono_seq_{};
  std::uint64_t published_ = 0;
};

}  // namespace xvert::hil
