#include "command_publisher.hpp"

#include "xvert/rt/clock.hpp"

namespace xvert::hil {

void CommandPublisher::PairWith(std::uint32_t run_id) {
  paired_run_ = run_id;
  if (frames_run_ != run_id) return;  // no frame of it seen: nobody to wait for
  const std::int64_t t0 = rt::MonotonicNs();
  if (!writer_.WaitForReaderOf(frames_writer_, kPairWait)) {
    ++unpaired_runs_;
    lines_.Printf("[hil] run %u: the command writer did not pair with the simulator's command reader within %lld s; "
                  "its first commands may be lost",
                  run_id, static_cast<long long>(kPairWait.count() / 1000));
    return;
  }
  const double waited_ms = double(rt::MonotonicNs() - t0) * 1e-6;
  if (waited_ms >= 1.0)
    lines_.Printf("[hil] run %u: the first command waited %.0f ms for the command writer to pair with the simulator",
                  run_id, waited_ms);
}

void CommandPublisher::Publish(std::uint32_t run_id, std::uint32_t seq, msg::CommandSource src, float delta_right_rad,
                               float delta_left_rad, float tau_right, float tau_left) {
  if (paired_run_ != run_id) PairWith(run_id);
  const float dr = delta_right_rad, dl = delta_left_rad, tr = tau_right, tl = tau_left;
  command_.run_id(run_id);
  command_.frame_seq(seq);
  const size_t slot = seq % LinkMonitor::kWindow;
  command_.frame_send_mono_ns(frame_mono_seq_[slot] == seq ? static_cast<std::uint64_t>(frame_mono_[slot]) : 0);
  command_.source(src);
  command_.delta_right_rad(dr);
  command_.delta_left_rad(dl);
  command_.tau_right(tr);
  command_.tau_left(tl);
  command_.delta_a_rad(0.5f * (dr - dl));
  command_.delta_e_rad(0.5f * (dr + dl));
  command_.tau_r(0.5f * (tr - tl));
  command_.tau_t(0.5f * (tr + tl));
  command_.send_mono_ns(static_cast<std::uint64_t>(rt::MonotonicNs()));
  if (writer_.Write(command_)) ++published_;
}

}  // namespace xvert::hil
