// The flight controller's side of one FC-link exchange (drivers/PROTOCOL.md,
// "Sequence numbers, run_id and the echo", "Flags", "boot_id and
// loop_counter"): what every FC of the rig does with a
// downlink that decoded, in one place. Used by the Arduino sketch
// (controllers/arduino/xvert_fc), the cycle probe (controllers/firmware),
// the processor-in-the-loop image (controllers/pil), xvert_fc_emulator and
// rt_sim's in-process responder (rt_sim/node/responder.hpp).
//
//   on the first valid frame of a new run_id: Reset(q_hover, sonar_m);
//   one FlightController::Step on the frame's sensors and references;
//   the reply: run_id, seq and send time echoed, loop_counter (replies since
//   boot, then +1), boot_id, the estimator_reset flag on the first reply
//   after a boot, ground_idle, the commands and the estimate.
// fc_proc_ns is the caller's (each FC measures its own time); decoding,
// dropping and sending are the caller's too (each has its own transport).
//
// Portable, as the code it joins (xvert_ctrl, xvert_link): header-only, no
// heap, no exceptions, no OS calls, float only.
#pragma once

#include <cstdint>

#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/link/protocol.hpp"

namespace xvert::fc {

// Hover: nose up, the body x axis along -D (ARCHITECTURE.md, "Frames and
// quaternions"); the attitude every Reset starts from.
inline constexpr ctrl::Quatf kHoverAttitude{0.70710678f, 0.0f, 0.70710678f, 0.0f};

// What an FC keeps from one exchange to the next, besides its controller.
struct ExchangeState {
  std::uint32_t boot_id = 0;       // random, non-zero, new at every boot
  std::uint32_t loop_counter = 0;  // replies since boot
  bool fresh_boot = true;          // the next reply carries estimator_reset
  bool have_run = false;
  std::uint32_t run_id = 0;
};

struct ExchangeResult {
  bool new_run = false;  // this frame began a run: the controller was Reset
  ctrl::FlightControllerOutput out;
};

// Power-on (or a reboot): a new boot_id, the counter at 0, the estimators
// and laws at rest, no run known.
inline void Boot(ctrl::FlightController& fc, ExchangeState& s, std::uint32_t boot_id) {
  s.boot_id = boot_id;
  s.loop_counter = 0;
  s.fresh_boot = true;
  s.have_run = false;
  s.run_id = 0;
  fc.Reset(kHoverAttitude, 0.0f);
}

// One valid downlink d: the controller's step and the reply *u (every field
// but fc_proc_ns, which is left 0). Advances the counters as for a reply
// sent: call it only for a frame that will be answered.
inline ExchangeResult Exchange(ctrl::FlightController& fc, ExchangeState& s, const link::Downlink& d,
                               link::Uplink* u) {
  ExchangeResult res;
  if (!s.have_run || d.run_id != s.run_id) {
    fc.Reset(kHoverAttitude, d.sonar_m);
    s.run_id = d.run_id;
    s.have_run = true;
    res.new_run = true;
  }

  ctrl::Sensors z;
  z.acc_mps2 = {d.acc_mps2[0], d.acc_mps2[1], d.acc_mps2[2]};
  z.gyr_radps = {d.gyr_radps[0], d.gyr_radps[1], d.gyr_radps[2]};
  z.sonar_m = d.sonar_m;  // the timeout value when the sonar got no echo, as the HC-SR04 reports
  ctrl::Reference r;
  r.u_mps = d.u_ref_mps;
  r.w_radps = {d.w_ref_radps[0], d.w_ref_radps[1], d.w_ref_radps[2]};
  r.pd_m = d.pd_ref_m;
  r.q = {d.q_ref[0], d.q_ref[1], d.q_ref[2], d.q_ref[3]};
  res.out = fc.Step(z, r);

  *u = link::Uplink{};
  u->flags = static_cast<std::uint16_t>((res.out.ground_idle ? link::kUplinkFlagGroundIdle : 0u) |
                                        (s.fresh_boot ? link::kUplinkFlagEstimatorReset : 0u));
  u->run_id = d.run_id;
  u->echo_seq = d.seq;
  u->echo_send_time_ns = d.send_time_ns;
  u->loop_counter = s.loop_counter;
  u->boot_id = s.boot_id;
  u->delta_right_rad = res.out.actuators.delta_right_rad;
  u->delta_left_rad = res.out.actuators.delta_left_rad;
  u->tau_right = res.out.actuators.tau_right;
  u->tau_left = res.out.actuators.tau_left;
  u->q_est[0] = res.out.estimate.q.w;
  u->q_est[1] = res.out.estimate.q.x;
  u->q_est[2] = res.out.estimate.q.y;
  u->q_est[3] = res.out.estimate.q.z;
  u->u_est_mps = res.out.estimate.u_mps;
  u->pd_est_m = res.out.estimate.pd_m;
  u->fc_proc_ns = 0;
  ++s.loop_counter;
  s.fresh_boot = false;
  return res;
}

}  // namespace xvert::fc
