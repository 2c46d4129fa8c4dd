#include "rt_loop.hpp"

#include <algorithm>
#include <cmath>

#include "xvert/rt/clock.hpp"
#include "xvert/sim/trim.hpp"

namespace xvert::sim::node {

const char* ToString(Mode m) {
  switch (m) {
    case Mode::kSil: return "sil";
    case Mode::kHitl: return "hitl";
    case Mode::kLockstep: return "lockstep";
  }
  return "?";
}

RtLoop::RtLoop(const Config& c)
    : cfg_(c),
      sim_(c.sim),
      watch_(c.stale_after_periods),
      timeline_(c.apply),
      compute_rng_(c.fc_compute_seed),
      delay_rng_(c.virtual_delay_seed) {
  if (c.mode == Mode::kSil) {
    error_ = fc_.Configure(c.fc);
  }
  if (sim_.repeats())
    total_steps_ = c.max_steps > 0 ? c.max_steps : INT64_MAX;  // a soak: until max_steps or stopped
  else
    total_steps_ = c.max_steps > 0 ? std::min<std::int64_t>(c.max_steps, sim_.total_steps()) : sim_.total_steps();
  rate_hz_ = 1.0 / c.sim.dt_s;
  period_ns_ = std::llround(c.sim.dt_s * 1e9);
  counters_.run_id = c.run_id;
  counters_.rate_hz = rate_hz_;
  counters_.apply_mode = static_cast<std::uint8_t>(c.apply);
  counters_.failsafe_action = static_cast<std::uint8_t>(c.failsafe);
  if (c.failsafe == FailsafeAction::kHover) {
    const double tau = SolveHoverTrim(sim_.model()).tau_t0;
    failsafe_input_ = PlantInput{0.0, 0.0, tau, tau};
  }
}

void RtLoop::SetGrant(const rt::RealtimeGrant& g) {
  counters_.realtime = g.realtime();
  counters_.priority = g.fifo ? g.priority : 0;
  counters_.cpu = g.pinned ? g.cpu : -1;
}

void RtLoop::Notify() { publish_signal_.Notify(); }

std::uint32_t RtLoop::RunIdOf(std::int64_t k) const {
  if (!sim_.repeats() || k <= 0) return cfg_.run_id;
  return cfg_.run_id + static_cast<std::uint32_t>(k / sim_.repetition_steps());
}

bool RtLoop::AcceptCommand(const CommandPod& c) {
  CommandExpectation e{RunIdOf(last_sent_seq_), last_sent_seq_, static_cast<float>(cfg_.sim.vehicle.elevon_max_rad)};
  if (sim_.repeats() && last_sent_seq_ >= sim_.repetition_steps()) {
    e.previous_run_id = e.run_id - 1u;
    e.run_first_seq = last_sent_seq_ - last_sent_seq_ % sim_.repetition_steps();
  }
  const std::optional<CommandReject> r = CheckCommand(c, e);
  if (!r) return true;
  ++counters_.commands_rejected[static_cast<std::size_t>(*r)];
  return false;
}

void RtLoop::AddToTimeline(const CommandPod& c, double arrive_s) {
  const auto seq = static_cast<std::int64_t>(c.frame_seq);
  if (!timeline_.Add(seq, static_cast<double>(seq) * sim_.dt_s(), arrive_s, c)) ++counters_.commands_overflow;
}

void RtLoop::SenseAndPublish(std::int64_t anchor_ns) {
  const SensedStep& st = sim_.Sense();
  FramePod f;
  f.run_id = RunIdOf(st.k);
  f.seq = static_cast<std::uint64_t>(st.k);
  f.sim_time_s = st.t_s;
  for (int i = 0; i < 3; ++i) {
    f.acc_mps2[static_cast<size_t>(i)] = static_cast<float>(st.z.acc_mps2[i]);
    f.gyr_radps[static_cast<size_t>(i)] = static_cast<float>(st.z.gyr_radps[i]);
  }
  f.sonar_m = static_cast<float>(st.z.sonar_m);
  f.sonar_timeout = st.z.sonar_timeout;
  f.u_ref_mps = static_cast<float>(st.ref.u_mps);
  f.pd_ref_m = static_cast<float>(st.ref.pd_m);
  for (int i = 0; i < 4; ++i) f.q_ref[static_cast<size_t>(i)] = static_cast<float>(st.ref.q[i]);
  f.send_mono_ns = rt::MonotonicNs();
  if (!frames_.Push(f)) ++counters_.frames_dropped;
  Notify();
  sensed_ = &st;
  frame_pending_ = true;
  frame_anchor_ns_ = anchor_ns;
  frame_send_ns_ = f.send_mono_ns;
  last_sent_seq_ = st.k;
  if (cfg_.mode != Mode::kSil) frame_sampled_to_sent_.Record(f.send_mono_ns - anchor_ns);
}

void RtLoop::TakeSilCommand() {
  const SensedStep& st = *sensed_;
  // As the real FC starts: from its first sonar reading (closed_loop.cpp),
  // and re-armed for each repetition of a soak.
  if (st.k % sim_.repetition_steps() == 0 && (st.k == 0 || sim_.repeats()))
    fc_.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, static_cast<float>(st.z.sonar_m));
  const ctrl::FlightControllerOutput out = fc_.Step(st.z.ToFloat(), st.ReferenceFloat());
  CommandPod c;
  c.run_id = RunIdOf(st.k);
  c.frame_seq = static_cast<std::uint64_t>(st.k);
  c.frame_send_mono_ns = frame_send_ns_;
  c.send_mono_ns = c.receive_mono_ns = rt::MonotonicNs();
  c.source = CommandSource::kSil;
  c.delta_right_rad = out.actuators.delta_right_rad;
  c.delta_left_rad = out.actuators.delta_left_rad;
  c.tau_right = out.actuators.tau_right;
  c.tau_left = out.actuators.tau_left;
  c.delta_a_rad = out.u.delta_a_rad;
  c.delta_e_rad = out.u.delta_e_rad;
  c.tau_r = out.u.tau_r;
  c.tau_t = out.u.tau_t;
  const double compute_s = cfg_.fc_compute.enabled() ? cfg_.fc_compute.Draw(compute_rng_).delay_s : 0.0;
  AddToTimeline(c, st.t_s + compute_s);
}

void RtLoop::TakeLockstepCommand() {
  const SensedStep& st = *sensed_;
  const auto k = static_cast<std::uint64_t>(st.k);
  const std::int64_t deadline = rt::MonotonicNs() + cfg_.lockstep_timeout_ns;
  CommandPod c, answer;
  bool answered = false;
  for (;;) {
    while (commands_.Pop(&c)) {
      ++counters_.commands_received;
      if (!AcceptCommand(c)) continue;
      if (c.frame_seq == k) {
        answer = c;
        answered = true;
      } else {
        AddToTimeline(c, st.t_s);  // an earlier frame's, after its own wait timed out
      }
    }
    if (answered) break;
    const std::int64_t now = rt::MonotonicNs();
    if (now >= deadline) {
      ++counters_.command_timeouts;
      break;
    }
    rt::SleepUntilNs(std::min(deadline, now + cfg_.lockstep_poll_ns));
  }
  // One draw of each model per frame, answered or not, as the batch replay
  // draws one per command: the same seeds give the same delays.
  const double compute_s = cfg_.fc_compute.enabled() ? cfg_.fc_compute.Draw(compute_rng_).delay_s : 0.0;
  const DelayModel::Sample d =
      cfg_.virtual_delay.enabled() ? cfg_.virtual_delay.Draw(delay_rng_) : DelayModel::Sample{};
  if (!answered) return;
  if (d.lost) {
    ++counters_.virtual_lost;
    return;
  }
  AddToTimeline(answer, st.t_s + compute_s + d.delay_s);
}

void RtLoop::DrainReceived(std::int64_t anchor_ns) {
  CommandPod c;
  while (commands_.Pop(&c)) {
    ++counters_.commands_received;
    if (!AcceptCommand(c) || !frame_pending_) continue;
    // Received during the pending frame's period [D_k, D_k+1): at
    // t_k + (R - D_k); received since this frame's deadline: in the next
    // period, at t_k+1 + (R - D_k+1).
    const std::int64_t r = c.receive_mono_ns;
    if (r >= anchor_ns) {
      AddToTimeline(c, sensed_->t_s + sim_.dt_s() + static_cast<double>(r - anchor_ns) * 1e-9);
    } else {
      const std::int64_t rel = std::clamp<std::int64_t>(r - frame_anchor_ns_, 0, period_ns_);
      AddToTimeline(c, sensed_->t_s + static_cast<double>(rel) * 1e-9);
    }
  }
}

void RtLoop::IntegratePeriod(std::int64_t now_ns) {
  const SensedStep& st = *sensed_;
  const std::int64_t k = st.k;
  const std::size_t n = timeline_.Period(st.t_s, sim_.dt_s(), segments_.data());
  // Stale since an earlier period's end: the failsafe's input replaces the
  // command in force until a new one takes effect.
  bool failsafe_acts = watch_.stale() && cfg_.failsafe != FailsafeAction::kHold;
  bool new_command = false;
  for (std::size_t i = 0; i < n; ++i) {
    const Timeline::Segment& g = segments_[i];
    pieces_[i].begin_s = g.begin_s;
    // Motors off and elevons centred until a first command arrives.
    pieces_[i].u = g.has_command ? PlantInput{g.payload.delta_right_rad, g.payload.delta_left_rad,
                                              g.payload.tau_right, g.payload.tau_left}
                                 : PlantInput{};
    if (g.fresh) failsafe_acts = false;
    if (failsafe_acts) pieces_[i].u = failsafe_input_;
    if (!g.fresh) continue;
    new_command = true;
    // A command taking effect: the delay the plant felt, and (from DDS)
    // its path's timing.
    const std::int64_t felt_ns = std::llround(g.delay_s * 1e9);
    loop_delay_total_.Record(felt_ns);
    if (cfg_.summary_period_steps > 0) loop_delay_summary_.Record(felt_ns);
    if (cfg_.mode == Mode::kSil) continue;
    const CommandPod& c = g.payload;
    const std::int64_t effect_ns =
        cfg_.mode == Mode::kHitl ? frame_anchor_ns_ + std::llround(g.begin_s * 1e9) : now_ns;
    command_dds_back_.Record(c.receive_mono_ns - c.send_mono_ns);
    command_wait_.Record(effect_ns - c.receive_mono_ns);
    frame_to_command_.Record(c.receive_mono_ns - c.frame_send_mono_ns);
    if (cfg_.summary_period_steps > 0) frame_to_command_summary_.Record(c.receive_mono_ns - c.frame_send_mono_ns);
  }
  sim_.ApplyPieces(pieces_.data(), n);
  frame_pending_ = false;

  // The command in force at the period's end, and its age in steps.
  const Timeline::Segment& last = segments_[n - 1];
  std::int64_t age = -1;
  if (last.has_command) {
    age = k - last.seq;
    ++counters_.command_age_hist[static_cast<size_t>(std::clamp<std::int64_t>(age, 0, kCommandAgeBins - 1))];
  } else {
    ++counters_.no_command_steps;
  }

  // Ground truth after the period.
  StatePod s;
  const StateVector& x = sim_.state();
  s.run_id = RunIdOf(k);
  s.seq = static_cast<std::uint64_t>(k);
  s.sim_time_s = sim_.time_s();
  for (int i = 0; i < 3; ++i) {
    s.p_ned_m[static_cast<size_t>(i)] = x[StateIndex::kP + i];
    s.v_body_mps[static_cast<size_t>(i)] = x[StateIndex::kV + i];
    s.w_body_radps[static_cast<size_t>(i)] = x[StateIndex::kW + i];
    s.specific_force_mps2[static_cast<size_t>(i)] = st.forces.specific_force_b[i];
  }
  for (int i = 0; i < 4; ++i) s.q[static_cast<size_t>(i)] = x[StateIndex::kQ + i];
  s.omega_rotor_radps = {x[StateIndex::kOmegaR], x[StateIndex::kOmegaL]};
  s.contacts = static_cast<std::uint16_t>(st.forces.contacts);
  s.applied_cmd_seq = last.has_command ? static_cast<std::uint64_t>(last.seq) : 0;
  s.command_age_steps = age;
  for (int i = 0; i < 4; ++i) s.q_ref[static_cast<size_t>(i)] = st.ref.q[i];
  if (last.has_command) s.u_att = {last.payload.delta_a_rad, last.payload.delta_e_rad, last.payload.tau_r};
  if (!states_.Push(s)) ++counters_.states_dropped;

  ++steps_;
  counters_.run_id = RunIdOf(k);
  counters_.steps = static_cast<std::uint64_t>(steps_);
  counters_.sim_time_s = sim_.time_s();

  if (cfg_.mode != Mode::kSil) {
    const CommandPathWatch::Event ev = watch_.EndOfPeriod(k, new_command, last.has_command);
    if (ev != CommandPathWatch::Event::kNone) event_pending_ = true;
    if (ev == CommandPathWatch::Event::kStale && cfg_.failsafe == FailsafeAction::kStop) {
      counters_.stopped_by_failsafe = true;
      total_steps_ = steps_;  // the run ends with this period
    }
  }
}

bool RtLoop::Step(const rt::PeriodicTimer::Tick* tick) {
  if (steps_ >= total_steps_) return false;
  const std::int64_t t0 = rt::MonotonicNs();
  if (tick) {
    wakeup_window_.Record(tick->latency_ns);
    wakeup_total_.Record(tick->latency_ns);
    if (cfg_.summary_period_steps > 0) wakeup_summary_.Record(tick->latency_ns);
    counters_.missed_deadlines += tick->missed;
  }
  // This frame's instant on the wall clock: the deadline the timer aimed at
  // (without a timer: now).
  const std::int64_t anchor = tick ? tick->deadline_ns : t0;
  const std::int64_t before = steps_;
  if (cfg_.mode == Mode::kHitl) {
    DrainReceived(anchor);
    if (frame_pending_) IntegratePeriod(rt::MonotonicNs());
    if (steps_ < total_steps_) SenseAndPublish(anchor);
  } else {
    SenseAndPublish(anchor);
    if (cfg_.mode == Mode::kSil)
      TakeSilCommand();
    else
      TakeLockstepCommand();
    IntegratePeriod(rt::MonotonicNs());
  }

  // The ground truth and statistics ride on the next frame's wake-up: one
  // futex wake per period, for the frame. The statistics' summaries are
  // bounded work (histogram walks) done here, inside the measured time.
  if (steps_ > before) {
    const bool close_summary = cfg_.summary_period_steps > 0 && steps_ % cfg_.summary_period_steps == 0;
    if (close_summary || event_pending_ || steps_ % cfg_.stats_period_steps == 0) PublishStats(close_summary);
    event_pending_ = false;
  }
  // HITL's last step sends no frame: its ground truth and statistics get a
  // wake-up of their own.
  if (steps_ >= total_steps_ && cfg_.mode == Mode::kHitl) Notify();
  const std::int64_t t1 = rt::MonotonicNs();
  compute_total_.Record(t1 - t0);
  if (cfg_.summary_period_steps > 0) compute_summary_.Record(t1 - t0);
  // Overrun: the work of this period ended after the next period began.
  if (tick && t1 > tick->deadline_ns + period_ns_) ++counters_.overruns;
  return steps_ < total_steps_;
}

LoopStatsPod RtLoop::Snapshot() const {
  LoopStatsPod p = counters_;
  p.wakeup_window = wakeup_window_.Summary();
  p.wakeup_total = wakeup_total_.Summary();
  p.compute_total = compute_total_.Summary();
  p.command_dds_back = command_dds_back_.Summary();
  p.command_wait = command_wait_.Summary();
  p.frame_to_command = frame_to_command_.Summary();
  p.loop_delay = loop_delay_total_.Summary();
  p.frame_sampled_to_sent = frame_sampled_to_sent_.Summary();
  p.commands_stale = timeline_.stale();
  p.stale_events = watch_.events();
  p.failsafe_periods = watch_.stale_periods();
  p.failsafe_longest_periods = watch_.longest_periods();
  p.failsafe_engaged = watch_.stale();
  p.failsafe_first_s = watch_.first_stale_k() >= 0 ? double(watch_.first_stale_k()) * sim_.dt_s() : -1.0;
  return p;
}

LoopStatsPod RtLoop::CloseSummaryWindow() {
  LoopStatsPod p = Snapshot();
  p.summary = true;
  p.wakeup_summary_window = wakeup_summary_.Summary();
  p.compute_summary_window = compute_summary_.Summary();
  p.frame_to_command_summary_window = frame_to_command_summary_.Summary();
  p.loop_delay_summary_window = loop_delay_summary_.Summary();
  loop_delay_summary_.Reset();
  wakeup_summary_.Reset();
  compute_summary_.Reset();
  frame_to_command_summary_.Reset();
  return p;
}

void RtLoop::PublishStats(bool close_summary) {
  const LoopStatsPod p = close_summary ? CloseSummaryWindow() : Snapshot();
  (void)stats_.Push(p);  // a full stats queue (a stalled publisher) drops this, the newest, snapshot
  wakeup_window_.Reset();
}

}  // namespace xvert::sim::node
