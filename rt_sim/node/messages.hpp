// Plain-data mirrors of the DDS types (idl/xvert_msgs.idl) that cross the
// lock-free queues between the real-time loop and the DDS threads. The
// generated classes are not trivially copyable; these are, and the DDS
// threads convert them (dds_bridge.cpp). Same fields, same units.
#pragma once

#include <array>
#include <cstdint>

#include "xvert/rt/latency_histogram.hpp"

namespace xvert::sim::node {

enum class CommandSource : std::uint8_t { kSil = 0, kFc = 1, kFailsafe = 2 };

struct FramePod {
  std::uint32_t run_id = 0;
  std::uint64_t seq = 0;
  double sim_time_s = 0.0;
  std::int64_t send_mono_ns = 0;
  std::array<float, 3> acc_mps2{};
  std::array<float, 3> gyr_radps{};
  float sonar_m = 0.0f;
  bool sonar_timeout = false;
  float u_ref_mps = 0.0f;
  std::array<float, 3> w_ref_radps{};
  float pd_ref_m = 0.0f;
  std::array<float, 4> q_ref{};
};

struct CommandPod {
  std::uint32_t run_id = 0;
  std::uint64_t frame_seq = 0;
  std::int64_t frame_send_mono_ns = 0;
  std::int64_t send_mono_ns = 0;
  std::int64_t receive_mono_ns = 0;  // when the subscriber thread took it (not on the wire)
  CommandSource source = CommandSource::kSil;
  // Set by the subscriber thread (not on the wire): written by the command
  // path's writer (command_check.hpp).
  bool from_expected_writer = true;
  float delta_right_rad = 0.0f, delta_left_rad = 0.0f, tau_right = 0.0f, tau_left = 0.0f;
  float delta_a_rad = 0.0f, delta_e_rad = 0.0f, tau_r = 0.0f, tau_t = 0.0f;
};

struct StatePod {
  std::uint32_t run_id = 0;
  std::uint64_t seq = 0;
  double sim_time_s = 0.0;
  std::array<double, 3> p_ned_m{};
  std::array<double, 3> v_body_mps{};
  std::array<double, 3> w_body_radps{};
  std::array<double, 4> q{};
  std::array<double, 2> omega_rotor_radps{};
  std::array<double, 3> specific_force_mps2{};
  std::uint16_t contacts = 0;
  std::uint64_t applied_cmd_seq = 0;
  std::int64_t command_age_steps = -1;
  // Not on the wire (VehicleState): for the run's tracking metrics.
  std::array<double, 4> q_ref{};
  std::array<float, 3> u_att{};  // delta_a, delta_e, tau_r applied over the step
};

// A latency distribution, as the histograms summarise it (trivially copyable).
using SummaryPod = rt::LatencySummary;

inline constexpr int kCommandAgeBins = 16;
inline constexpr int kCommandRejectReasons = 6;  // command_check.hpp's CommandReject

struct LoopStatsPod {
  std::uint32_t run_id = 0;
  std::uint64_t steps = 0;
  double sim_time_s = 0.0;
  bool realtime = false;
  std::int32_t priority = 0;
  std::int32_t cpu = -1;
  double rate_hz = 0.0;
  std::uint64_t overruns = 0;
  std::uint64_t missed_deadlines = 0;
  std::uint64_t command_timeouts = 0;
  std::uint64_t commands_received = 0;
  std::uint64_t frames_dropped = 0;   // frames the publisher queue could not take
  std::uint64_t states_dropped = 0;   // ground-truth samples the publisher queue could not take
  SummaryPod wakeup_window, wakeup_total, compute_total;
  // Commands from DDS (HITL, lockstep), each at its first use:
  SummaryPod command_dds_back;    // rt_sim receive - command send (same host)
  SummaryPod command_wait;        // first applied (step start) - rt_sim receive
  SummaryPod frame_to_command;    // command receive - its frame's send: the whole loop out and back
  // Every mode: the delay the plant felt, per command at the instant it
  // took effect: from its frame's sampling instant (the period's deadline,
  // t_k in simulation time) to then. HITL: sampled -> sent + frame_to_command
  // + command_wait, exactly.
  SummaryPod loop_delay;
  SummaryPod frame_sampled_to_sent;  // the frame's deadline -> handed to the publisher (HITL, lockstep)
  std::uint8_t apply_mode = 0;       // sim::ApplyMode
  std::uint64_t commands_stale = 0;  // arrived after a newer one took effect: never applied
  std::uint64_t commands_overflow = 0;  // found the plant's timeline full (a virtual delay beyond 0.6 s)
  std::uint64_t virtual_lost = 0;    // lockstep: commands the virtual delay model lost
  // Commands refused before the plant, by reason (command_check.hpp's
  // CommandReject order).
  std::array<std::uint64_t, kCommandRejectReasons> commands_rejected{};
  // The failsafe (command_path_watch.hpp): times the command path went
  // stale, periods spent stale, the longest episode, whether it is stale
  // now, the simulation time it first went stale (-1: never), the action.
  std::uint64_t stale_events = 0;
  std::uint64_t failsafe_periods = 0;
  std::uint64_t failsafe_longest_periods = 0;
  bool failsafe_engaged = false;
  double failsafe_first_s = -1.0;
  std::uint8_t failsafe_action = 0;  // FailsafeAction
  bool stopped_by_failsafe = false;  // FailsafeAction::kStop ended the run
  std::array<std::uint64_t, kCommandAgeBins> command_age_hist{};
  std::uint64_t no_command_steps = 0;
  // Soak summaries (RtLoop::Config::summary_period_steps): set on the
  // snapshot that closes a summary window, with that window's distributions
  // (not on the wire).
  bool summary = false;
  bool final_window = false;  // the last, partial window, after the loop ended
  SummaryPod wakeup_summary_window, compute_summary_window, frame_to_command_summary_window, loop_delay_summary_window;
};

}  // namespace xvert::sim::node
