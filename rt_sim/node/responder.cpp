#include "responder.hpp"

#include <chrono>

#include "xvert/rt/clock.hpp"

namespace xvert::sim::node {

void Responder::Run(dds::Reader<msg::SensorFrame>& frames, dds::Writer<msg::ActuatorCommand>& commands,
                    const std::atomic<bool>& done) {
  msg::SensorFrame f;
  msg::ActuatorCommand c;
  while (!done.load(std::memory_order_acquire)) {
    if (!frames.WaitTake(&f, std::chrono::milliseconds(20))) continue;
    Answer(f, &c);
    c.send_mono_ns(static_cast<std::uint64_t>(rt::MonotonicNs()));
    if (commands.Write(c)) ++commands_;
  }
}

void Responder::Answer(const msg::SensorFrame& f, msg::ActuatorCommand* c) {
  // The frame as the FC-link's downlink carries it (the same floats), and
  // the exchange every FC of the rig makes of it.
  link::Downlink d;
  d.run_id = f.run_id();
  d.seq = static_cast<std::uint32_t>(f.seq());
  d.send_time_ns = f.send_mono_ns();
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    d.acc_mps2[k] = f.acc_mps2()[k];
    d.gyr_radps[k] = f.gyr_radps()[k];
    d.w_ref_radps[k] = f.w_ref_radps()[k];
  }
  d.sonar_m = f.sonar_m();
  d.u_ref_mps = f.u_ref_mps();
  d.pd_ref_m = f.pd_ref_m();
  for (std::size_t k = 0; k < 4; ++k) d.q_ref[k] = f.q_ref()[k];
  link::Uplink u;
  const ctrl::FlightControllerOutput out = fc::Exchange(fc_, exchange_, d, &u).out;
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
