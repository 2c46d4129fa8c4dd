#include "responder.hpp"

#include <chrono>

#include "xvert/rt/clock.hpp"

namespace xvert::sim::node {

void Responder::Run(dds::Reader<msg::SensorFrame>& frames, dds::Writer<msg::ActuatorCommand>& commands,
                    const std::atomic<bool>& done) {
  msg::SensorFrame f;
  msg::ActuatorCommand c;
  bool first = true;
  std::uint32_t run = 0;
  while (!done.load(std::memory_order_acquire)) {
    if (!frames.WaitTake(&f, std::chrono::milliseconds(20))) continue;
    if (first || f.run_id() != run) {  // as a real FC: re-armed for each new run
      fc_.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, f.sonar_m());
      first = false;
      run = f.run_id();
    }
    Answer(f, &c);
    c.send_mono_ns(static_cast<std::uint64_t>(rt::MonotonicNs()));
    if (commands.Write(c)) ++commands_;
  }
}

void Responder::Answer(const msg::SensorFrame& f, msg::ActuatorCommand* c) {
  ctrl::Sensors z;
  z.acc_mps2 = {f.acc_mps2()[0], f.acc_mps2()[1], f.acc_mps2()[2]};
  z.gyr_radps = {f.gyr_radps()[0], f.gyr_radps()[1], f.gyr_radps()[2]};
  z.sonar_m = f.sonar_m();
  ctrl::Reference r;
  r.u_mps = f.u_ref_mps();
  r.w_radps = {f.w_ref_radps()[0], f.w_ref_radps()[1], f.w_ref_radps()[2]};
  r.pd_m = f.pd_ref_m();
  r.q = {f.q_ref()[0], f.q_ref()[1], f.q_ref()[2], f.q_ref()[3]};
  const ctrl::FlightControllerOutput out = fc_.Step(z, r);
  c->run_id(f.run_id());
  c->frame_seq(f.seq());
  c->frame_send_mono_ns(f.send_mono_ns());
  c->source(msg::COMMAND_FC);
  c->delta_right_rad(out.actuators.delta_right_rad);
  c->delta_left_rad(out.actuators.delta_left_rad);
  c->tau_right(out.actuators.tau_right);
  c->tau_left(out.actuators.tau_left);
  c->delta_a_rad(out.u.delta_a_rad);
  c->delta_e_rad(out.u.delta_e_rad);
  c->tau_r(out.u.tau_r);
  c->tau_t(out.u.tau_t);
}

}  // namespace xvert::sim::node
