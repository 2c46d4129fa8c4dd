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
// The first command of a run waits (up to kPairWait) until the command
// writer has paired with a reader of the simulator that sent the run's
// frames (the participant of their DDS writer). The two sides of a match
// pair separately: the simulator's reader may see this writer before this
// writer sees that reader (a Discovery Server relays each side's
// announcement on its own; DDS Security exchanges each side's crypto
// tokens on its own), and a command written before this side has paired
// never reaches the simulator: in lockstep, a timeout of the first frame.
// When the simulator waited for its peers before its first step, the
// pairing is done by then and nothing waits. A run that does not pair in
// time is said once and counted (unpaired_runs).
//
// The sample is made once and reused: constructing a generated type
// re-registers every type object of the IDL (fastddsgen 2.x puts
// registerxvert_msgsTypes() in each constructor), map look-ups by string
// that cost more than the write itself.
//
// Threads: the uplink thread only.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>

#include "log_lines.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/hil/link_monitor.hpp"
#include "xvert_msgs.h"

namespace xvert::hil {

class CommandPublisher {
 public:
  static constexpr std::chrono::milliseconds kPairWait{5000};

  CommandPublisher(dds::Writer<msg::ActuatorCommand>& writer, LogLines& lines) : writer_(writer), lines_(lines) {}

  // Frame seq of run run_id went out; the simulator (its frame writer:
  // `writer`) sent it at frame_mono_ns.
  void OnFrameSent(std::uint32_t run_id, std::uint32_t seq, std::int64_t frame_mono_ns,
                   const std::array<std::uint8_t, 16>& writer) {
    frame_mono_[seq % LinkMonitor::kWindow] = frame_mono_ns;
    frame_mono_seq_[seq % LinkMonitor::kWindow] = seq;
    if (frames_run_ != run_id) {
      frames_run_ = run_id;
      frames_writer_ = writer;
    }
  }

  void Publish(std::uint32_t run_id, std::uint32_t seq, msg::CommandSource src, float delta_right_rad,
               float delta_left_rad, float tau_right, float tau_left);
  std::uint64_t published() const { return published_; }  // writes that succeeded
  std::uint64_t unpaired_runs() const { return unpaired_runs_; }

 private:
  void PairWith(std::uint32_t run_id);

  dds::Writer<msg::ActuatorCommand>& writer_;
  LogLines& lines_;
  std::optional<std::uint32_t> frames_run_, paired_run_;  // the runs of the last frame sent, the last pairing
  std::array<std::uint8_t, 16> frames_writer_{};
  std::uint64_t unpaired_runs_ = 0;
  msg::ActuatorCommand command_;
  std::array<std::int64_t, LinkMonitor::kWindow> frame_mono_{};
  std::array<std::uint32_t, LinkMonitor::kWindow> frame_mono_seq_{};
  std::uint64_t published_ = 0;
};

}  // namespace xvert::hil
