#include "rt_loop.hpp"

#include <algorithm>
#include <cmath>

#include "xvert/rt/clock.hpp"

namespace xvert::sim::node {

const char* ToString(Mode m) {
  switch (m) {
    case Mode::kSil: return "sil";
    case Mode::kHitl: return "hitl";
    case Mode::kLockstep: return "lockstep";
  }
  return "?";
}

namespace {

SummaryPod ToPod(const rt::LatencySummary& s) {
  return {s.count, s.min_ns, s.p50_ns, s.p90_ns, s.p99_ns, s.p999_ns, s.max_ns};
}

}  // namespace

RtLoop::RtLoop(const Config& c) : cfg_(c), sim_(c.sim) {
  if (c.mode == Mode::kSil) {
    error_ = fc_.Configure(c.fc);
    if (!error_) fc_.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, static_cast<float>(sim_.InitialSonarRange()));
  }
  if (sim_.repeats())
    total_steps_ = c.max_steps > 0 ? c.max_steps : INT64_MAX;  // a soak: until max_steps or stopped
  else
    total_steps_ = c.max_steps > 0 ? std::min<std::int64_t>(c.max_steps, sim_.total_steps()) : sim_.total_steps();
  rate_hz_ = 1.0 / c.sim.dt_s;
  period_ns_ = std::llround(c.sim.dt_s * 1e9);
  counters_.run_id = c.run_id;
  counters_.rate_hz = rate_hz_;
}

void RtLoop::SetGrant(const rt::RealtimeGrant& g) {
  counters_.realtime = g.realtime();
  counters_.priority = g.fifo ? g.priority : 0;
  counters_.cpu = g.pinned ? g.cpu : -1;
}

void RtLoop::Notify() {
  publish_signal_.fetch_add(1, std::memory_order_release);
  publish_signal_.notify_one();
}

void RtLoop::DrainCommands(std::int64_t k) {
  CommandPod c;
  while (commands_.Pop(&c)) {
    ++counters_.commands_received;
    // Only this run's commands, never one for a frame not yet sent, and
    // never an older one than the command already held.
    if (c.run_id != cfg_.run_id || c.frame_seq > static_cast<std::uint64_t>(k)) continue;
    if (have_command_ && c.frame_seq <= command_.frame_seq) continue;
    command_ = c;
    have_command_ = true;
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

  // 1-2: sense and hand the frame over.
  const SensedStep& st = sim_.Sense();
  const std::int64_t k = st.k;
  FramePod f;
  f.run_id = cfg_.run_id;
  f.seq = static_cast<std::uint64_t>(k);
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

  // 3: the command.
  switch (cfg_.mode) {
    case Mode::kSil: {
      const ctrl::FlightControllerOutput out = fc_.Step(st.z.ToFloat(), st.ReferenceFloat());
      command_.run_id = cfg_.run_id;
      command_.frame_seq = static_cast<std::uint64_t>(k);
      command_.frame_send_mono_ns = f.send_mono_ns;
      command_.send_mono_ns = command_.receive_mono_ns = rt::MonotonicNs();
      command_.source = CommandSource::kSil;
      command_.delta_right_rad = out.actuators.delta_right_rad;
      command_.delta_left_rad = out.actuators.delta_left_rad;
      command_.tau_right = out.actuators.tau_right;
      command_.tau_left = out.actuators.tau_left;
      command_.delta_a_rad = out.u.delta_a_rad;
      command_.delta_e_rad = out.u.delta_e_rad;
      command_.tau_r = out.u.tau_r;
      command_.tau_t = out.u.tau_t;
      have_command_ = true;
      break;
    }
    case Mode::kHitl:
      DrainCommands(k);
      break;
    case Mode::kLockstep: {
      const std::int64_t deadline = rt::MonotonicNs() + cfg_.lockstep_timeout_ns;
      for (;;) {
        DrainCommands(k);
        if (have_command_ && command_.frame_seq == static_cast<std::uint64_t>(k)) break;
        const std::int64_t now = rt::MonotonicNs();
        if (now >= deadline) {
          ++counters_.command_timeouts;
          break;
        }
        rt::SleepUntilNs(std::min(deadline, now + cfg_.lockstep_poll_ns));
      }
      break;
    }
  }

  // 4: the plant over the period, with the command held (motors off and
  // elevons centred until a first command arrives).
  PlantInput u{};
  std::int64_t age = -1;
  if (have_command_ && cfg_.mode != Mode::kSil && command_.frame_seq != last_measured_seq_) {
    // A command from DDS, applied for the first time: its path's timing.
    last_measured_seq_ = command_.frame_seq;
    command_dds_back_.Record(command_.receive_mono_ns - command_.send_mono_ns);
    command_wait_.Record(rt::MonotonicNs() - command_.receive_mono_ns);
    frame_to_command_.Record(command_.receive_mono_ns - command_.frame_send_mono_ns);
    if (cfg_.summary_period_steps > 0)
      frame_to_command_summary_.Record(command_.receive_mono_ns - command_.frame_send_mono_ns);
  }
  if (have_command_) {
    u = {command_.delta_right_rad, command_.delta_left_rad, command_.tau_right, command_.tau_left};
    age = k - static_cast<std::int64_t>(command_.frame_seq);
    ++counters_.command_age_hist[static_cast<size_t>(std::min<std::int64_t>(age, kCommandAgeBins - 1))];
  } else {
    ++counters_.no_command_steps;
  }
  sim_.Apply(u);

  // 5: ground truth after the step.
  StatePod s;
  const StateVector& x = sim_.state();
  s.run_id = cfg_.run_id;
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
  s.applied_cmd_seq = have_command_ ? command_.frame_seq : 0;
  s.command_age_steps = age;
  for (int i = 0; i < 4; ++i) s.q_ref[static_cast<size_t>(i)] = st.ref.q[i];
  if (have_command_) s.u_att = {command_.delta_a_rad, command_.delta_e_rad, command_.tau_r};
  if (!states_.Push(s)) ++counters_.states_dropped;

  ++steps_;
  counters_.steps = static_cast<std::uint64_t>(steps_);
  counters_.sim_time_s = sim_.time_s();
  // The ground truth and statistics ride on the next frame's wake-up: one
  // futex wake per period, for the frame. The statistics' summaries are
  // bounded work (histogram walks) done here, inside the measured time.
  const bool close_summary = cfg_.summary_period_steps > 0 && steps_ % cfg_.summary_period_steps == 0;
  if (close_summary || steps_ % cfg_.stats_period_steps == 0) PublishStats(close_summary);
  const std::int64_t t1 = rt::MonotonicNs();
  compute_total_.Record(t1 - t0);
  if (cfg_.summary_period_steps > 0) compute_summary_.Record(t1 - t0);
  // Overrun: the work of this period ended after the next period began.
  if (tick && t1 > tick->deadline_ns + period_ns_) ++counters_.overruns;
  return steps_ < total_steps_;
}

LoopStatsPod RtLoop::Snapshot() const {
  LoopStatsPod p = counters_;
  p.wakeup_window = ToPod(wakeup_window_.Summary());
  p.wakeup_total = ToPod(wakeup_total_.Summary());
  p.compute_total = ToPod(compute_total_.Summary());
  p.command_dds_back = ToPod(command_dds_back_.Summary());
  p.command_wait = ToPod(command_wait_.Summary());
  p.frame_to_command = ToPod(frame_to_command_.Summary());
  return p;
}

LoopStatsPod RtLoop::CloseSummaryWindow() {
  LoopStatsPod p = Snapshot();
  p.summary = true;
  p.wakeup_summary_window = ToPod(wakeup_summary_.Summary());
  p.compute_summary_window = ToPod(compute_summary_.Summary());
  p.frame_to_command_summary_window = ToPod(frame_to_command_summary_.Summary());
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
