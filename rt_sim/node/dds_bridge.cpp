#include "dds_bridge.hpp"

#include "xvert/dds/latency_summary.hpp"

namespace xvert::sim::node {

msg::SensorFrame ToMsg(const FramePod& p) {
  msg::SensorFrame m;
  m.run_id(p.run_id);
  m.seq(p.seq);
  m.sim_time_s(p.sim_time_s);
  m.send_mono_ns(static_cast<std::uint64_t>(p.send_mono_ns));
  m.acc_mps2(p.acc_mps2);
  m.gyr_radps(p.gyr_radps);
  m.sonar_m(p.sonar_m);
  m.sonar_timeout(p.sonar_timeout);
  m.u_ref_mps(p.u_ref_mps);
  m.w_ref_radps(p.w_ref_radps);
  m.pd_ref_m(p.pd_ref_m);
  m.q_ref(p.q_ref);
  return m;
}

msg::VehicleState ToMsg(const StatePod& p) {
  msg::VehicleState m;
  m.run_id(p.run_id);
  m.seq(p.seq);
  m.sim_time_s(p.sim_time_s);
  m.p_ned_m(p.p_ned_m);
  m.v_body_mps(p.v_body_mps);
  m.w_body_radps(p.w_body_radps);
  m.q(p.q);
  m.omega_rotor_radps(p.omega_rotor_radps);
  m.specific_force_mps2(p.specific_force_mps2);
  m.contacts(p.contacts);
  m.applied_cmd_seq(p.applied_cmd_seq);
  m.command_age_steps(static_cast<std::int32_t>(p.command_age_steps));
  return m;
}

msg::LoopStats ToMsg(const LoopStatsPod& p) {
  msg::LoopStats m;
  m.run_id(p.run_id);
  m.steps(p.steps);
  m.sim_time_s(p.sim_time_s);
  m.realtime(p.realtime);
  m.priority(p.priority);
  m.cpu(p.cpu);
  m.rate_hz(p.rate_hz);
  m.overruns(p.overruns);
  m.missed_deadlines(p.missed_deadlines);
  m.command_timeouts(p.command_timeouts);
  m.commands_received(p.commands_received);
  m.frames_dropped(p.frames_dropped);
  m.wakeup_window(dds::ToMsg(p.wakeup_window));
  m.wakeup_total(dds::ToMsg(p.wakeup_total));
  m.compute_total(dds::ToMsg(p.compute_total));
  m.command_age_hist(p.command_age_hist);
  m.no_command_steps(p.no_command_steps);
  m.loop_delay_total(dds::ToMsg(p.loop_delay));
  m.apply_mode(p.apply_mode);
  m.commands_stale(p.commands_stale);
  m.commands_rejected(p.commands_rejected);
  m.stale_events(p.stale_events);
  m.failsafe_periods(p.failsafe_periods);
  m.failsafe_longest_periods(p.failsafe_longest_periods);
  m.failsafe_engaged(p.failsafe_engaged);
  m.failsafe_action(p.failsafe_action);
  return m;
}

CommandPod FromMsg(const msg::ActuatorCommand& m) {
  CommandPod p;
  p.run_id = m.run_id();
  p.frame_seq = m.frame_seq();
  p.frame_send_mono_ns = static_cast<std::int64_t>(m.frame_send_mono_ns());
  p.send_mono_ns = static_cast<std::int64_t>(m.send_mono_ns());
  p.source = m.source() == msg::COMMAND_SIL ? CommandSource::kSil
             : m.source() == msg::COMMAND_FC ? CommandSource::kFc
                                             : CommandSource::kFailsafe;
  p.delta_right_rad = m.delta_right_rad();
  p.delta_left_rad = m.delta_left_rad();
  p.tau_right = m.tau_right();
  p.tau_left = m.tau_left();
  p.delta_a_rad = m.delta_a_rad();
  p.delta_e_rad = m.delta_e_rad();
  p.tau_r = m.tau_r();
  p.tau_t = m.tau_t();
  return p;
}

}  // namespace xvert::sim::node
