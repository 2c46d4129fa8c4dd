#include "node.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>
#include <thread>

#include "command_writer_gate.hpp"
#include "xvert/msg/topics.hpp"
#include "xvert/rt/clock.hpp"
#include "xvert/rt/process_memory.hpp"
#include "xvert/rt/rotating_file.hpp"
#include "xvert/rt/stop_signal.hpp"
#include "xvert_msgs.h"

namespace xvert::sim::node {

namespace {

using std::chrono::milliseconds;

// The pinned server counts as dead, and another server-role writer may take
// its place, after this many periods without a command from it.
constexpr std::int64_t kPinnedServerSilentPeriods = 4;

// The command reader keeps this many samples, not the profile's 1 (or
// lockstep's 8): commands that arrive together (a stranger's beside the
// server's, or a burst after a stall) must all reach the check, so that a
// refused writer cannot push the server's command out of the history.
constexpr int kCommandReaderDepth = 64;

// Until `until`: a participant of the server role that reads frames and
// writes commands in this partition.
bool WaitForServer(const dds::Participant& p, std::chrono::steady_clock::time_point until) {
  const auto has = [](const std::vector<std::string>& v, std::string_view t) {
    return std::find(v.begin(), v.end(), t) != v.end();
  };
  for (;;) {
    for (const dds::DiscoveredParticipant& d : p.Discovered())
      if (d.name == dds::role::kServer && has(d.reads, msg::topic::kSensorFrame) &&
          has(d.writes, msg::topic::kActuatorCommand))
        return true;
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(milliseconds(10));
  }
}

template <typename A, typename B>
void CopyArray(const A& from, B& to) {
  for (size_t i = 0; i < to.size(); ++i) to[i] = static_cast<typename B::value_type>(from[i]);
}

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

msg::LatencySummary ToMsg(const SummaryPod& p) {
  msg::LatencySummary m;
  m.count(p.count);
  m.min_ns(p.min_ns);
  m.p50_ns(p.p50_ns);
  m.p90_ns(p.p90_ns);
  m.p99_ns(p.p99_ns);
  m.p999_ns(p.p999_ns);
  m.max_ns(p.max_ns);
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
  m.wakeup_window(ToMsg(p.wakeup_window));
  m.wakeup_total(ToMsg(p.wakeup_total));
  m.compute_total(ToMsg(p.compute_total));
  m.command_age_hist(p.command_age_hist);
  m.no_command_steps(p.no_command_steps);
  m.loop_delay_total(ToMsg(p.loop_delay));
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


constexpr const char* kTruthHeader =
    "seq,sim_time_s,pn_m,pe_m,pd_m,u_mps,v_mps,w_mps,p_radps,q_radps,r_radps,q0,q1,q2,q3,omega_r_radps,"
    "omega_l_radps,contacts,applied_cmd_seq,command_age_steps,qref0,qref1,qref2,qref3,delta_a_rad,delta_e_rad,"
    "tau_r\n";

void WriteTruthRow(rt::RotatingFile& f, const StatePod& s) {
  char row[768];
  const int n = std::snprintf(row, sizeof row,
               "%" PRIu64 ",%.3f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
               "%.17g,%.17g,%u,%" PRIu64 ",%" PRId64 ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
               s.seq, s.sim_time_s, s.p_ned_m[0], s.p_ned_m[1], s.p_ned_m[2], s.v_body_mps[0], s.v_body_mps[1],
               s.v_body_mps[2], s.w_body_radps[0], s.w_body_radps[1], s.w_body_radps[2], s.q[0], s.q[1], s.q[2],
               s.q[3], s.omega_rotor_radps[0], s.omega_rotor_radps[1], unsigned(s.contacts), s.applied_cmd_seq,
               s.command_age_steps, s.q_ref[0], s.q_ref[1], s.q_ref[2], s.q_ref[3], double(s.u_att[0]),
               double(s.u_att[1]), double(s.u_att[2]));
  const bool ok = n > 0 && f.Write(row, std::min(sizeof row - 1, static_cast<size_t>(n)));
  if (!ok && f.records_lost() == 1)  // said once, live; the report and the exit status say the rest
    std::fprintf(stderr, "[rt_sim] ground-truth CSV: ROWS ARE BEING LOST: %s\n", f.last_error().c_str());
}

std::string SummaryJson(const SummaryPod& s);

// Soak summaries: one window's counts (the difference of two cumulative
// snapshots) and distributions, beside the whole run's.
struct SummaryWriter {
  std::FILE* jsonl = nullptr;
  std::uint64_t index = 0;
  std::int64_t t0_ns = 0;
  std::int64_t last_ns = 0;
  LoopStatsPod prev;
  std::uint64_t prev_frames = 0, prev_taken = 0;

  static std::string Counts(const LoopStatsPod& c, const LoopStatsPod& p, std::uint64_t frames,
                            std::uint64_t taken) {
    std::ostringstream os;
    os << "\"steps\": " << c.steps - p.steps << ", \"frames_published\": " << frames
       << ", \"commands_taken\": " << taken << ", \"commands_received\": " << c.commands_received - p.commands_received
       << ", \"no_command_steps\": " << c.no_command_steps - p.no_command_steps
       << ", \"command_timeouts\": " << c.command_timeouts - p.command_timeouts
       << ", \"overruns\": " << c.overruns - p.overruns << ", \"missed_deadlines\": " << c.missed_deadlines - p.missed_deadlines
       << ", \"frames_dropped\": " << c.frames_dropped - p.frames_dropped
       << ", \"states_dropped\": " << c.states_dropped - p.states_dropped << ", \"command_age_hist\": [";
    for (int i = 0; i < kCommandAgeBins; ++i) {
      const auto b = static_cast<size_t>(i);
      os << (i ? ", " : "") << c.command_age_hist[b] - p.command_age_hist[b];
    }
    os << "]";
    return os.str();
  }

  void Write(const LoopStatsPod& st, bool final_window, std::uint64_t frames, std::uint64_t taken,
             const RepetitionStats& reps) {
    const std::int64_t now = rt::MonotonicNs();
    const rt::ProcessMemory mem = rt::ReadProcessMemory();
    const LoopStatsPod zero{};
    const double age0 = st.steps > prev.steps ? 100.0 * double(st.command_age_hist[0] - prev.command_age_hist[0]) /
                                                    double(st.steps - prev.steps)
                                              : 0.0;
    std::fprintf(stderr,
                 "[rt_sim] summary %" PRIu64 "%s: %.0f s, steps %" PRIu64 " (total %" PRIu64 "), frames %" PRIu64
                 ", commands %" PRIu64 ", timeouts %" PRIu64 ", overruns %" PRIu64 ", missed %" PRIu64
                 " | wake-up [us] window p50 %.0f p99 %.0f p99.9 %.0f max %.0f, total p99 %.0f max %.0f | frame->command "
                 "p50 %.0f p99 %.0f | loop delay p50 %.0f p99 %.0f | age 0: %.1f %% | RSS %.1f MiB | repetitions %" PRIu64 "\n",
                 index, final_window ? " (final)" : "", double(now - last_ns) * 1e-9, st.steps - prev.steps, st.steps,
                 frames - prev_frames, st.commands_received - prev.commands_received,
                 st.command_timeouts - prev.command_timeouts, st.overruns - prev.overruns,
                 st.missed_deadlines - prev.missed_deadlines, double(st.wakeup_summary_window.p50_ns) * 1e-3,
                 double(st.wakeup_summary_window.p99_ns) * 1e-3, double(st.wakeup_summary_window.p999_ns) * 1e-3,
                 double(st.wakeup_summary_window.max_ns) * 1e-3, double(st.wakeup_total.p99_ns) * 1e-3,
                 double(st.wakeup_total.max_ns) * 1e-3, double(st.frame_to_command_summary_window.p50_ns) * 1e-3,
                 double(st.frame_to_command_summary_window.p99_ns) * 1e-3,
                 double(st.loop_delay_summary_window.p50_ns) * 1e-3, double(st.loop_delay_summary_window.p99_ns) * 1e-3,
                 age0, double(mem.rss_kib) / 1024.0,
                 reps.completed);
    if (jsonl) {
      std::ostringstream os;
      os.precision(9);
      os << "{\"process\": \"rt_sim\", \"type\": \"summary\", \"index\": " << index
         << ", \"final\": " << (final_window ? "true" : "false") << ", \"unix_s\": " << std::fixed
         << double(rt::RealtimeNs()) * 1e-9 << std::defaultfloat
         << ", \"elapsed_s\": " << double(now - t0_ns) * 1e-9 << ", \"window_s\": " << double(now - last_ns) * 1e-9
         << ", \"sim_time_s\": " << st.sim_time_s << ", \"rss_kib\": " << mem.rss_kib
         << ", \"hwm_kib\": " << mem.hwm_kib << ",\n \"window\": {"
         << Counts(st, prev, frames - prev_frames, taken - prev_taken)
         << ", \"wakeup\": " << SummaryJson(st.wakeup_summary_window)
         << ", \"compute\": " << SummaryJson(st.compute_summary_window)
         << ", \"frame_to_command\": " << SummaryJson(st.frame_to_command_summary_window)
         << ", \"loop_delay\": " << SummaryJson(st.loop_delay_summary_window) << "},\n \"total\": {"
         << Counts(st, zero, frames, taken) << ", \"wakeup\": " << SummaryJson(st.wakeup_total)
         << ", \"compute\": " << SummaryJson(st.compute_total)
         << ", \"frame_to_command\": " << SummaryJson(st.frame_to_command)
         << ", \"loop_delay\": " << SummaryJson(st.loop_delay) << "},\n \"repetitions\": {\"completed\": "
         << reps.completed << ", \"valid\": " << reps.valid << ", \"ground_contact\": " << reps.ground_contact
         << ", \"last_rms_q_mean\": " << reps.last.rms_q_mean << ", \"last_mu_mean\": " << reps.last.mu_mean
         << ", \"worst_rms_q_mean\": " << reps.rms_q_mean_worst << "}}";
      std::string line = os.str();
      // One object per line (JSON Lines): the breaks above are for the source only.
      for (char& c : line) {
        if (c == '\n') c = ' ';
      }
      line += '\n';
      Put(line);
    }
    ++index;
    last_ns = now;
    prev = st;
    prev_frames = frames;
    prev_taken = taken;
  }

  void WriteRepetition(std::uint64_t rep, bool valid, const TrackingMetrics& m, bool touched) {
    if (valid) {
      std::fprintf(stderr,
                   "[rt_sim] repetition %" PRIu64 ": RMS_q %.4f %.4f %.4f mean %.4f; mu %.4f %.4f %.4f mean %.4f; "
                   "ground contact in flight: %s\n",
                   rep, m.rms_q[0], m.rms_q[1], m.rms_q[2], m.rms_q_mean, m.mu[0], m.mu[1], m.mu[2], m.mu_mean,
                   touched ? "YES" : "no");
    } else {
      std::fprintf(stderr, "[rt_sim] repetition %" PRIu64 ": no metrics (a ground-truth sample was lost)\n", rep);
    }
    if (!jsonl) return;
    std::ostringstream os;
    os << "{\"process\": \"rt_sim\", \"type\": \"repetition\", \"repetition\": " << rep
       << ", \"unix_s\": " << std::fixed << double(rt::RealtimeNs()) * 1e-9 << std::defaultfloat
       << ", \"valid\": " << (valid ? "true" : "false") << ", \"rms_q\": [" << m.rms_q[0] << ", " << m.rms_q[1]
       << ", " << m.rms_q[2] << "], \"rms_q_mean\": " << m.rms_q_mean << ", \"mu\": [" << m.mu[0] << ", " << m.mu[1]
       << ", " << m.mu[2] << "], \"mu_mean\": " << m.mu_mean
       << ", \"ground_contact_in_flight\": " << (touched ? "true" : "false") << "}\n";
    Put(os.str());
  }

  // One JSON line, flushed; a line that did not reach the kernel whole is
  // counted lost (said once, live). A torn line is possible only on a
  // failed flush; the project's readers skip a line that does not parse
  // and count it.
  std::uint64_t lines_lost = 0;
  void Put(const std::string& line) {
    const bool ok = std::fputs(line.c_str(), jsonl) >= 0 && std::fflush(jsonl) == 0;
    if (ok) return;
    if (++lines_lost == 1) std::fprintf(stderr, "[rt_sim] soak summaries: LINES ARE BEING LOST: %s\n", std::strerror(errno));
    std::clearerr(jsonl);
  }
};

// Faults said as they happen, whatever the progress setting: commands
// refused (a line per statistics snapshot that finds more), the command
// path going stale and coming back (at most a line a second each, with
// the totals, so that a lossy link does not flood the terminal).
struct FaultCrier {
  LoopStatsPod said;  // the last snapshot spoken of
  std::int64_t stale_line_ns = 0, back_line_ns = 0;
  std::uint64_t stale_said = 0;  // stale events spoken of

  void Say(const LoopStatsPod& st, const NodeOptions& o) {
    const std::int64_t now = rt::MonotonicNs();
    if (st.commands_rejected != said.commands_rejected) {
      std::string reasons;
      for (int i = 0; i < kCommandRejectReasons; ++i) {
        const auto b = static_cast<size_t>(i);
        if (st.commands_rejected[b] == said.commands_rejected[b]) continue;
        reasons += " " + std::string(ToString(static_cast<CommandReject>(i))) + " +" +
                   std::to_string(st.commands_rejected[b] - said.commands_rejected[b]) + " (total " +
                   std::to_string(st.commands_rejected[b]) + ")";
      }
      std::fprintf(stderr, "[rt_sim] t %.3f s: REFUSED commands before the plant:%s\n", st.sim_time_s,
                   reasons.c_str());
    }
    if (st.stale_events != stale_said && (stale_said == 0 || now - stale_line_ns >= 1'000'000'000)) {
      std::fprintf(stderr,
                   "[rt_sim] t %.3f s: COMMAND PATH STALE: %" PRId64 " periods without a new command (%" PRIu64
                   " times so far, %" PRIu64 " periods stale in all); failsafe: %s%s\n",
                   st.sim_time_s, o.loop.stale_after_periods, st.stale_events, st.failsafe_periods,
                   ToString(o.loop.failsafe), st.stopped_by_failsafe ? ", the run stops" : "");
      stale_said = st.stale_events;
      stale_line_ns = now;
    }
    if (said.failsafe_engaged && !st.failsafe_engaged && now - back_line_ns >= 1'000'000'000) {
      std::fprintf(stderr, "[rt_sim] t %.3f s: command path back (longest stale episode so far %.0f ms)\n",
                   st.sim_time_s, double(st.failsafe_longest_periods) / st.rate_hz * 1e3);
      back_line_ns = now;
    }
    said = st;
  }
};

void PrintProgress(const LoopStatsPod& p, std::int64_t total_steps) {
  std::fprintf(stderr,
               "[rt_sim] t %6.1f s  step %7" PRIu64 "/%" PRId64 "  wake-up p50 %5.0f us p99 %6.0f us max %7.0f us  "
               "overruns %" PRIu64 "  missed %" PRIu64 "  commands %" PRIu64 "  timeouts %" PRIu64 "\n",
               p.sim_time_s, p.steps, total_steps, double(p.wakeup_window.p50_ns) * 1e-3,
               double(p.wakeup_window.p99_ns) * 1e-3, double(p.wakeup_window.max_ns) * 1e-3, p.overruns,
               p.missed_deadlines, p.commands_received, p.command_timeouts);
}

}  // namespace

NodeResult RunNode(const NodeOptions& o, const std::atomic<bool>* stop) {
  NodeResult res;
  res.metadata = rt::CollectRunMetadata();
  // The loop owns its queues (a few hundred kB): on the heap, before the
  // real-time thread starts.
  auto loop = std::make_unique<RtLoop>(o.loop);
  if (loop->error()) {
    res.error = std::string("flight controller parameter '") + loop->error() + "' is invalid";
    return res;
  }

  // Thread placement: the calling thread moves to the DDS CPU first, so that
  // every thread created from here on (Fast DDS's own receive, event and
  // discovery threads included) inherits it and keeps off the loop's CPU.
  // The loop thread gets the original mask back, then pins itself.
  struct MaskGuard {  // the caller gets its CPU mask back on every return
    cpu_set_t mask;
    MaskGuard() {
      CPU_ZERO(&mask);
      pthread_getaffinity_np(pthread_self(), sizeof mask, &mask);
    }
    ~MaskGuard() { pthread_setaffinity_np(pthread_self(), sizeof mask, &mask); }
  } const caller_mask;
  const cpu_set_t& original_mask = caller_mask.mask;
  rt::PinCurrentThread(o.publisher_cpu);

  // Every thread Fast DDS makes for the participant and its endpoints
  // inherits this thread's scheduling: SCHED_FIFO at loop.dds_priority, so
  // that a command reaches the loop's reader on time on a busy machine.
  auto dds_fifo = std::make_unique<rt::ScopedFifo>(o.dds_priority);
  res.dds_priority_granted = o.dds_priority > 0 && dds_fifo->granted();
  std::string err;
  // Discovery data: which participant wrote a command (the server's role,
  // command_writer_gate.hpp), and which role a frame reader has.
  dds::DdsConfig dds_config = o.dds;
  dds_config.track_discovery = true;
  auto participant = dds::Participant::Create(dds_config, &err);
  if (!participant) {
    res.error = "DDS participant: " + err;
    return res;
  }
  // Lockstep needs every frame and command: reliable streams (dds::Qos).
  const dds::Qos stream_qos = o.loop.mode == Mode::kLockstep ? dds::Qos::kLockstep : dds::Qos::kPeriodic;
  auto frame_writer = participant->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, stream_qos, &err);
  auto state_writer =
      frame_writer ? participant->MakeWriter<msg::VehicleState>(msg::topic::kVehicleState, dds::Qos::kPeriodic, &err)
                   : nullptr;
  auto stats_writer =
      state_writer ? participant->MakeWriter<msg::LoopStats>(msg::topic::kLoopStats, dds::Qos::kStats, &err) : nullptr;
  auto command_reader =
      stats_writer
          ? participant->MakeReader<msg::ActuatorCommand>(msg::topic::kActuatorCommand, stream_qos, &err,
                                                          kCommandReaderDepth)
          : nullptr;
  if (!command_reader) {
    res.error = "DDS endpoints: " + err;
    return res;
  }
  std::unique_ptr<dds::Reader<msg::SensorFrame>> responder_reader;
  std::unique_ptr<dds::Writer<msg::ActuatorCommand>> responder_writer;
  ctrl::FlightController responder_fc;
  if (o.responder) {
    if (const char* e = responder_fc.Configure(o.responder_fc)) {
      res.error = std::string("responder flight controller parameter '") + e + "' is invalid";
      return res;
    }
    responder_reader = participant->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, stream_qos, &err);
    responder_writer =
        responder_reader
            ? participant->MakeWriter<msg::ActuatorCommand>(msg::topic::kActuatorCommand, stream_qos, &err)
            : nullptr;
    if (!responder_writer) {
      res.error = "DDS responder endpoints: " + err;
      return res;
    }
    // The loop must not start before the command path exists, or lockstep
    // would count the discovery time as timeouts.
    // With DDS Security even the participant's own endpoints exchange
    // crypto tokens before they match: slower on a loaded host.
    const milliseconds own(o.dds.security.enabled ? 30000 : 5000);
    if (!frame_writer->WaitForMatch(1, own) || !command_reader->WaitForMatch(1, own)) {
      res.error = "DDS: the in-process responder did not match within " + std::to_string(own.count() / 1000) + " s";
      return res;
    }
  }

  dds_fifo.reset();  // the DDS threads are made

  if (o.wait_for_readers > 0) {
    const auto timeout = milliseconds(static_cast<std::int64_t>(o.wait_timeout_s * 1000.0));
    const auto until = std::chrono::steady_clock::now() + timeout;
    if (!frame_writer->WaitForMatch(o.wait_for_readers + (o.responder ? 1 : 0), timeout)) {
      res.error = "DDS: fewer than " + std::to_string(o.wait_for_readers) + " frame readers matched within " +
                  std::to_string(o.wait_timeout_s) + " s";
      return res;
    }
    // HITL and lockstep through a server: one of them must be the server's,
    // with its command writer, or the first frames go unanswered.
    if (o.loop.mode != Mode::kSil && !o.responder && !WaitForServer(*participant, until)) {
      res.error = "DDS: " + std::to_string(o.wait_for_readers) + " frame readers matched, but no " +
                  std::string(dds::role::kServer) + " reading frames and writing commands in partition '" +
                  o.dds.partition + "' within " + std::to_string(o.wait_timeout_s) + " s";
      return res;
    }
    // Seen in discovery is not yet matched: with DDS Security the command
    // writer pairs with our reader only after the crypto tokens are
    // exchanged, and a command written before that is lost (a lockstep
    // timeout, seconds after the handshake on a loaded host).
    if (o.loop.mode != Mode::kSil && !o.responder) {
      const auto left = std::chrono::duration_cast<milliseconds>(until - std::chrono::steady_clock::now());
      if (!command_reader->WaitForMatch(1, std::max(left, milliseconds(0)))) {
        res.error = "DDS: the " + std::string(dds::role::kServer) + " is there, but its command writer did not match " +
                    "rt_sim's command reader within " + std::to_string(o.wait_timeout_s) + " s";
        return res;
      }
      // Our reader matches once it has the writer's crypto tokens, the
      // server's writer once it has ours: the two sides pair separately,
      // and a command written before the writer's side has paired is lost
      // (seen: a lockstep timeout at frame 0). A second for the other side.
      if (o.dds.security.enabled) std::this_thread::sleep_for(milliseconds(1000));
    }
  }

  rt::RotatingFile truth_file;
  const bool truth = !o.truth_csv_path.empty();
  if (truth) {
    rt::RotatingFile::Options to;
    to.path = o.truth_csv_path;
    to.max_bytes = o.truth_max_bytes;
    to.keep = o.truth_keep;
    to.preamble = kTruthHeader;
    if (!truth_file.Open(to, &err)) {
      res.error = err;
      return res;
    }
  }
  if (o.keep_truth && !loop->simulator().repeats()) res.truth.reserve(static_cast<size_t>(loop->total_steps()));
  SummaryWriter summary;
  const bool summaries = o.loop.summary_period_steps > 0;
  if (summaries && !o.summary_jsonl_path.empty()) {
    summary.jsonl = std::fopen(o.summary_jsonl_path.c_str(), "w");
    if (!summary.jsonl) {
      res.error = o.summary_jsonl_path + ": cannot open for writing";
      return res;
    }
  }

  std::atomic<bool> done{false}, subscriber_done{false};
  std::atomic<std::uint64_t> commands_taken{0}, commands_dds_stamped{0}, command_writer_changes{0};
  std::uint64_t frames_published = 0, states_published = 0, responder_commands = 0;
  // For the tracking metrics: bounded by the run's length, or by one
  // repetition of a repeating maneuver (each repetition gets its own).
  const Simulator& simulator = loop->simulator();
  const bool repeat = simulator.repeats();
  const std::uint64_t rep_steps = static_cast<std::uint64_t>(simulator.repetition_steps());
  const auto n_steps = static_cast<size_t>(repeat ? simulator.repetition_steps() : loop->total_steps());
  const ManeuverParams& man = o.loop.sim.maneuver;
  std::vector<double> m_t;
  std::vector<std::array<double, 4>> m_q, m_qref;
  std::vector<std::array<double, 3>> m_u;
  m_t.reserve(n_steps);
  m_q.reserve(n_steps);
  m_qref.reserve(n_steps);
  m_u.reserve(n_steps);
  const double flight_from = loop->simulator().maneuver().ClimbEndTime();
  const double flight_to = o.loop.sim.maneuver.landing_time_s;
  bool touched = false;
  bool metrics_gap = false;

  // The threads that hand samples between the loop and DDS (publisher,
  // subscriber, responder) run where and as Fast DDS's own do: pinned to the
  // DDS CPU, SCHED_FIFO at loop.dds_priority when it is set, so that a frame
  // goes out and a command comes in on time on a busy machine.
  auto enter_dds_thread = [&o] {
    if (o.dds_priority <= 0) {
      rt::PinCurrentThread(o.publisher_cpu);
      return;
    }
    rt::RealtimeRequest req;
    req.priority = o.dds_priority;
    req.cpu = o.publisher_cpu;
    req.lock_memory = false;
    req.prefault_stack_bytes = 64 * 1024;
    (void)rt::EnterRealtime(req);
  };
  // Publisher: everything the loop hands over goes out, in order, until the
  // loop has finished and its queues are empty.
  std::thread publisher([&] {
    enter_dds_thread();
    auto& signal = loop->publish_signal();
    std::uint32_t seen = signal.load(std::memory_order_acquire);
    FramePod f;
    StatePod s;
    LoopStatsPod st;
    FaultCrier faults;
    std::array<double, 4> last_q{M_SQRT1_2, 0.0, M_SQRT1_2, 0.0};  // resting on the tail
    if (repeat) {
      // The per-repetition metrics' working memory (ComputeMetrics' own
      // buffers, from this thread's heap) is faulted in now, not at the end
      // of the first repetition: after warm-up the resident size stays flat.
      m_t.resize(n_steps);
      m_q.resize(n_steps);
      m_qref.resize(n_steps);
      m_u.resize(n_steps);
      (void)ComputeMetrics(m_t, m_q, m_qref, m_u, man.metric_start_s, man.metric_end_s);
      m_t.clear();
      m_q.clear();
      m_qref.clear();
      m_u.clear();
    }
    summary.t0_ns = summary.last_ns = rt::MonotonicNs();
    for (;;) {
      const bool finishing = done.load(std::memory_order_acquire);
      bool any = false;
      while (loop->frames_out().Pop(&f)) {
        any = true;
        if (frame_writer->Write(ToMsg(f))) ++frames_published;
      }
      while (loop->states_out().Pop(&s)) {
        any = true;
        if (state_writer->Write(ToMsg(s))) ++states_published;
        if (truth) WriteTruthRow(truth_file, s);
        if (o.keep_truth) res.truth.push_back(s);
        const std::uint64_t k_rep = repeat ? s.seq % rep_steps : s.seq;  // the step within its repetition
        if (k_rep != m_t.size()) metrics_gap = true;  // a ground-truth sample was lost
        // The time of the step within its repetition (the run's own time
        // when the maneuver does not repeat, exactly as the batch loop has it).
        const double t_step = repeat ? double(k_rep) * o.loop.sim.dt_s : s.sim_time_s - o.loop.sim.dt_s;
        if (m_t.size() < n_steps && !metrics_gap) {
          // The state after step seq, against the reference of step seq + 1
          // would be off by one: use the reference of the frame itself and
          // the state before the step, as the batch loop does.
          m_t.push_back(t_step);
          m_q.push_back(last_q);
          m_qref.push_back(s.q_ref);
          m_u.push_back({double(s.u_att[0]), double(s.u_att[1]), double(s.u_att[2])});
        }
        last_q = s.q;
        if (t_step >= flight_from && t_step <= flight_to && s.contacts > 0) touched = true;
        if (repeat && k_rep == rep_steps - 1) {
          // A repetition ends: its metrics, then a fresh record (the
          // vectors keep their capacity: no allocation after the first).
          RepetitionStats& rs = res.repetitions;
          const bool valid = !metrics_gap && !m_t.empty() && m_t.back() >= man.metric_end_s - 1e-9;
          TrackingMetrics m;
          if (valid) {
            m = ComputeMetrics(m_t, m_q, m_qref, m_u, man.metric_start_s, man.metric_end_s);
            ++rs.valid;
            rs.rms_q_mean_sum += m.rms_q_mean;
            rs.mu_mean_sum += m.mu_mean;
            rs.rms_q_mean_worst = std::max(rs.rms_q_mean_worst, m.rms_q_mean);
            rs.mu_mean_worst = std::max(rs.mu_mean_worst, m.mu_mean);
            rs.last = m;
          }
          if (touched) ++rs.ground_contact;
          ++rs.completed;
          if (summaries) summary.WriteRepetition(rs.completed, valid, m, touched);
          m_t.clear();
          m_q.clear();
          m_qref.clear();
          m_u.clear();
          metrics_gap = false;
          touched = false;
        }
      }
      while (loop->stats_out().Pop(&st)) {
        any = true;
        stats_writer->Write(ToMsg(st));
        faults.Say(st, o);
        if (o.progress && !finishing && !summaries) PrintProgress(st, loop->total_steps());
        if (st.summary) {
          summary.Write(st, st.final_window, frames_published, commands_taken.load(std::memory_order_relaxed),
                        res.repetitions);
          ++res.summaries;
        }
      }
      if (finishing && !any) break;
      if (!any) {
        signal.wait(seen, std::memory_order_acquire);
        seen = signal.load(std::memory_order_acquire);
      }
    }
  });

  // Subscriber: commands into the loop's queue.
  std::thread subscriber([&] {
    enter_dds_thread();
    msg::ActuatorCommand c;
    dds::SampleMeta meta;
    CommandWriterGate gate(*participant, o.responder, kPinnedServerSilentPeriods * loop->period_ns());
    while (!subscriber_done.load(std::memory_order_acquire)) {
      if (!command_reader->WaitTake(&c, milliseconds(20), &meta)) continue;
      const std::int64_t taken_ns = rt::MonotonicNs();
      commands_taken.fetch_add(1, std::memory_order_relaxed);
      CommandPod p = FromMsg(c);
      p.from_expected_writer = gate.Expected(meta.writer_guid, taken_ns);
      command_writer_changes.store(gate.changes(), std::memory_order_relaxed);
      // When DDS received it (this thread wakes a little later), else now.
      const bool stamped = meta.reception_mono_ns > 0 && meta.reception_mono_ns <= taken_ns;
      p.receive_mono_ns = stamped ? meta.reception_mono_ns : taken_ns;
      if (stamped) commands_dds_stamped.fetch_add(1, std::memory_order_relaxed);
      (void)loop->commands_in().Push(p);  // a full queue means the loop is gone
    }
  });

  // Responder: the portable flight controller behind DDS, in this process.
  std::thread responder;
  if (o.responder) {
    responder = std::thread([&] {
      enter_dds_thread();
      msg::SensorFrame f;
      msg::ActuatorCommand c;
      bool first = true;
      std::uint32_t run = 0;
      while (!done.load(std::memory_order_acquire)) {
        if (!responder_reader->WaitTake(&f, milliseconds(20))) continue;
        if (first || f.run_id() != run) {  // as a real FC: re-armed for each new run
          responder_fc.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, f.sonar_m());
          first = false;
          run = f.run_id();
        }
        ctrl::Sensors z;
        z.acc_mps2 = {f.acc_mps2()[0], f.acc_mps2()[1], f.acc_mps2()[2]};
        z.gyr_radps = {f.gyr_radps()[0], f.gyr_radps()[1], f.gyr_radps()[2]};
        z.sonar_m = f.sonar_m();
        ctrl::Reference r;
        r.u_mps = f.u_ref_mps();
        r.w_radps = {f.w_ref_radps()[0], f.w_ref_radps()[1], f.w_ref_radps()[2]};
        r.pd_m = f.pd_ref_m();
        r.q = {f.q_ref()[0], f.q_ref()[1], f.q_ref()[2], f.q_ref()[3]};
        const ctrl::FlightControllerOutput out = responder_fc.Step(z, r);
        c.run_id(f.run_id());
        c.frame_seq(f.seq());
        c.frame_send_mono_ns(f.send_mono_ns());
        c.source(msg::COMMAND_FC);
        c.delta_right_rad(out.actuators.delta_right_rad);
        c.delta_left_rad(out.actuators.delta_left_rad);
        c.tau_right(out.actuators.tau_right);
        c.tau_left(out.actuators.tau_left);
        c.delta_a_rad(out.u.delta_a_rad);
        c.delta_e_rad(out.u.delta_e_rad);
        c.tau_r(out.u.tau_r);
        c.tau_t(out.u.tau_t);
        c.send_mono_ns(static_cast<std::uint64_t>(rt::MonotonicNs()));
        if (responder_writer->Write(c)) ++responder_commands;
      }
    });
  }

  // The real-time loop, with the CPUs kept out of deep idle states for the
  // run (cyclictest's default too).
  const rt::CpuLatencyRequest pm_qos(o.realtime.priority > 0 ? o.cpu_dma_latency_us : -1);
  res.cpu_dma_latency_us = pm_qos.active() ? pm_qos.latency_us() : -1;
  std::thread rt_thread([&] {
    pthread_setaffinity_np(pthread_self(), sizeof original_mask, &original_mask);
    res.grant = rt::EnterRealtime(o.realtime);
    loop->SetGrant(res.grant);
    const bool paced = o.clock_paced && o.loop.mode != Mode::kLockstep;
    if (paced) {
      const auto period_ns = static_cast<std::int64_t>(o.loop.sim.dt_s * 1e9 + 0.5);
      rt::PeriodicTimer timer(period_ns);
      timer.Start(rt::MonotonicNs() + period_ns);
      while (!(stop && stop->load(std::memory_order_relaxed))) {
        const rt::PeriodicTimer::Tick tick = timer.WaitNext();
        if (!loop->Step(&tick)) break;
      }
    } else {
      while (!(stop && stop->load(std::memory_order_relaxed)) && loop->Step(nullptr)) {
      }
    }
  });
  rt_thread.join();
  res.interrupted = stop && stop->load() && loop->steps() < loop->total_steps();

  // The final statistics go out too (this thread is now the queue's only
  // producer: the loop thread has ended).
  res.stats = loop->Snapshot();
  (void)loop->stats_out().Push(res.stats);
  loop->publish_signal().fetch_add(1, std::memory_order_release);  // out now, not after the linger
  loop->publish_signal().notify_all();
  // Commands still on their way answer frames of this run: count them.
  if (o.linger_s > 0.0) std::this_thread::sleep_for(milliseconds(static_cast<std::int64_t>(o.linger_s * 1e3)));
  subscriber_done.store(true, std::memory_order_release);
  command_reader->Wake();
  subscriber.join();
  // The last, partial summary window, once every command is counted.
  if (summaries) {
    LoopStatsPod last = loop->CloseSummaryWindow();
    last.final_window = true;
    (void)loop->stats_out().Push(last);
  }
  done.store(true, std::memory_order_release);
  loop->publish_signal().fetch_add(1, std::memory_order_release);
  loop->publish_signal().notify_all();
  command_reader->Wake();
  if (responder_reader) responder_reader->Wake();
  publisher.join();
  if (responder.joinable()) responder.join();
  truth_file.Close();
  if (summary.jsonl) std::fclose(summary.jsonl);
  res.truth_rotations = truth_file.rotations();
  res.truth_csv = truth;
  res.truth_rows_written = truth_file.records_written();
  res.truth_rows_lost = truth_file.records_lost();
  res.truth_rows_on_disk = truth_file.records_on_disk();
  if (truth_file.records_lost() > 0) res.truth_write_error = truth_file.last_error();
  res.summary_lines_lost = summary.lines_lost;
  res.commands_taken = commands_taken.load();
  res.commands_dds_stamped = commands_dds_stamped.load();
  res.command_writer_changes = command_writer_changes.load();
  res.wakeup_hist = loop->wakeup_total();
  if (!repeat && !metrics_gap && !m_t.empty() && m_t.back() >= man.metric_end_s - 1e-9) {
    res.metrics = ComputeMetrics(m_t, m_q, m_qref, m_u, man.metric_start_s, man.metric_end_s);
    res.metrics_valid = true;
  }
  res.touched_ground_in_flight = touched;
  res.frames_published = frames_published;
  res.states_published = states_published;
  res.responder_commands = responder_commands;
  res.ok = true;
  return res;
}

namespace {

std::string Us(std::int64_t ns) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", double(ns) * 1e-3);
  return b;
}

std::string SummaryLine(const char* name, const SummaryPod& s) {
  std::ostringstream os;
  os << "  " << name << " [us]: n " << s.count << "  min " << Us(s.min_ns) << "  p50 " << Us(s.p50_ns) << "  p90 "
     << Us(s.p90_ns) << "  p99 " << Us(s.p99_ns) << "  p99.9 " << Us(s.p999_ns) << "  max " << Us(s.max_ns) << "\n";
  return os.str();
}

std::string SummaryJson(const SummaryPod& s) {
  std::ostringstream os;
  os << "{\"count\": " << s.count << ", \"min_ns\": " << s.min_ns << ", \"p50_ns\": " << s.p50_ns
     << ", \"p90_ns\": " << s.p90_ns << ", \"p99_ns\": " << s.p99_ns << ", \"p999_ns\": " << s.p999_ns
     << ", \"max_ns\": " << s.max_ns << "}";
  return os.str();
}

std::uint64_t RefusedTotal(const LoopStatsPod& s) {
  std::uint64_t n = 0;
  for (const std::uint64_t c : s.commands_rejected) n += c;
  return n;
}

}  // namespace

std::string FormatReport(const NodeOptions& o, const NodeResult& r) {
  std::ostringstream os;
  const LoopStatsPod& s = r.stats;
  os << "rt_sim report: mode " << ToString(o.loop.mode) << ", " << s.rate_hz << " Hz, " << s.steps << " steps ("
     << s.sim_time_s << " s)" << (r.interrupted ? ", interrupted" : "") << "\n";
  os << "  real-time: " << (s.realtime ? "yes" : "NO (not a real-time run)") << ", SCHED_FIFO priority "
     << s.priority << ", cpu " << s.cpu << ", DDS threads on cpu " << o.publisher_cpu
     << (r.dds_priority_granted ? " at SCHED_FIFO " + std::to_string(o.dds_priority)
                                : std::string(o.dds_priority > 0 ? " (SCHED_FIFO refused)" : ""))
     << ", cpu_dma_latency "
     << (r.cpu_dma_latency_us >= 0 ? std::to_string(r.cpu_dma_latency_us) + " us" : std::string("not held"));
  if (!r.grant.note.empty()) os << " (" << r.grant.note << ")";
  os << "\n";
  os << "  host " << r.metadata.hostname << ", kernel " << r.metadata.kernel_release << ", preemption "
     << r.metadata.preemption << ", governor " << r.metadata.cpu_governor << ", config " << o.config_hash << "\n";
  os << SummaryLine("wake-up latency", s.wakeup_total);
  os << SummaryLine("step compute   ", s.compute_total);
  os << "  overruns " << s.overruns << ", missed deadlines " << s.missed_deadlines << ", lockstep timeouts "
     << s.command_timeouts << ", frames dropped " << s.frames_dropped << ", ground-truth samples dropped "
     << s.states_dropped << "\n";
  os << "  commands received " << s.commands_received << ", steps without any command " << s.no_command_steps
     << "\n  command age [steps]:";
  for (int i = 0; i < kCommandAgeBins; ++i) {
    if (s.command_age_hist[static_cast<size_t>(i)] == 0) continue;
    os << "  " << i << (i == kCommandAgeBins - 1 ? "+" : "") << ": " << s.command_age_hist[static_cast<size_t>(i)];
  }
  os << "\n";
  os << "  commands take effect: " << sim::ToString(o.loop.apply);
  if (o.loop.fc_compute.enabled()) os << "; FC compute modelled: " << o.loop.fc_compute.Describe();
  if (o.loop.virtual_delay.enabled()) os << "; virtual link delay: " << o.loop.virtual_delay.Describe();
  os << "; stale commands (older than the one in force) " << s.commands_stale;
  if (s.virtual_lost > 0) os << ", lost by the virtual delay " << s.virtual_lost;
  if (s.commands_overflow > 0) os << ", timeline full " << s.commands_overflow;
  os << "\n";
  if (o.loop.mode != Mode::kSil) {
    os << "  commands refused before the plant " << RefusedTotal(s);
    for (int i = 0; i < kCommandRejectReasons; ++i)
      if (s.commands_rejected[static_cast<size_t>(i)] > 0)
        os << ", " << ToString(static_cast<CommandReject>(i)) << " " << s.commands_rejected[static_cast<size_t>(i)];
    if (r.command_writer_changes > 0) os << "; the server's writer changed " << r.command_writer_changes << " times";
    os << "\n  failsafe " << ToString(o.loop.failsafe) << " after " << o.loop.stale_after_periods
       << " periods without a new command: the command path went stale " << s.stale_events << " times";
    if (s.stale_events > 0) {
      os << ", first at t " << s.failsafe_first_s << " s, " << s.failsafe_periods << " periods stale in all, longest "
         << double(s.failsafe_longest_periods) / s.rate_hz * 1e3 << " ms";
      if (s.failsafe_engaged) os << ", still stale at the end";
    }
    if (s.stopped_by_failsafe) os << "; the run was STOPPED by the failsafe";
    os << "\n";
  }
  os << SummaryLine("loop delay the plant felt (frame sampled -> command in effect)", s.loop_delay);
  if (o.loop.mode != Mode::kSil) {
    os << SummaryLine("  frame sampled -> frame sent (wake-up, integration, sensing) ", s.frame_sampled_to_sent);
    os << SummaryLine("  frame sent -> command received (DDS, server, FC, DDS)      ", s.frame_to_command);
    os << SummaryLine("  command received -> in effect in the plant                 ", s.command_wait);
    os << SummaryLine("command DDS hop back (command send -> rt_sim receive)", s.command_dds_back);
  }
  if (r.metrics_valid) {
    const TrackingMetrics& m = r.metrics;
    char b[256];
    std::snprintf(b, sizeof b,
                  "  tracking (%.0f-%.0f s): RMS_q %.4f %.4f %.4f mean %.4f; mu %.4f %.4f %.4f mean %.4f; "
                  "ground contact in flight: %s\n",
                  o.loop.sim.maneuver.metric_start_s, o.loop.sim.maneuver.metric_end_s, m.rms_q[0], m.rms_q[1],
                  m.rms_q[2], m.rms_q_mean, m.mu[0], m.mu[1], m.mu[2], m.mu_mean,
                  r.touched_ground_in_flight ? "YES" : "no");
    os << b;
  }
  if (o.loop.sim.repeat_maneuver) {
    const RepetitionStats& rs = r.repetitions;
    char b[256];
    std::snprintf(b, sizeof b,
                  "  soak: %" PRIu64 " repetitions of the maneuver (%" PRIu64 " with metrics): RMS_q mean avg %.4f "
                  "worst %.4f; mu mean avg %.4f worst %.4f; %" PRIu64 " with ground contact in flight\n",
                  rs.completed, rs.valid, rs.valid ? rs.rms_q_mean_sum / double(rs.valid) : 0.0, rs.rms_q_mean_worst,
                  rs.valid ? rs.mu_mean_sum / double(rs.valid) : 0.0, rs.mu_mean_worst, rs.ground_contact);
    os << b;
  }
  if (!o.truth_csv_path.empty())
    os << "  ground-truth CSV " << o.truth_csv_path << ": " << r.truth_rows_written << " rows written, "
       << r.truth_rows_on_disk << " on disk, " << r.truth_rows_lost << " lost to failed writes"
       << (r.truth_write_error.empty() ? "" : " (" + r.truth_write_error + ")") << ", " << r.truth_rotations
       << " rotations" << (r.truth_rows_lost > 0 ? ": ROWS LOST" : "") << "\n";
  if (r.summary_lines_lost > 0) os << "  soak summaries: " << r.summary_lines_lost << " lines LOST to failed writes\n";
  os << "  published: frames " << r.frames_published << ", ground truth " << r.states_published
     << "; commands taken " << r.commands_taken << " (" << r.commands_dds_stamped
     << " with DDS's reception stamp, the rest stamped when taken)";
  if (o.responder) os << ", responder commands " << r.responder_commands;
  os << "\n";
  return os.str();
}

std::string ReportJson(const NodeOptions& o, const NodeResult& r) {
  const LoopStatsPod& s = r.stats;
  std::ostringstream os;
  os << "{\n  \"mode\": \"" << ToString(o.loop.mode) << "\",\n  \"rate_hz\": " << s.rate_hz
     << ",\n  \"steps\": " << s.steps << ",\n  \"sim_time_s\": " << s.sim_time_s
     << ",\n  \"interrupted\": " << (r.interrupted ? "true" : "false")
     << ",\n  \"realtime\": " << (s.realtime ? "true" : "false") << ",\n  \"priority\": " << s.priority
     << ",\n  \"cpu\": " << s.cpu << ",\n  \"dds_cpu\": " << o.publisher_cpu
     << ",\n  \"dds_priority\": " << (r.dds_priority_granted ? o.dds_priority : 0)
     << ",\n  \"cpu_dma_latency_us\": " << r.cpu_dma_latency_us << ",\n  \"realtime_note\": " << rt::JsonQuote(r.grant.note)
     << ",\n  \"config_hash\": " << rt::JsonQuote(o.config_hash)
     << ",\n  \"metadata\": " << rt::ToJson(r.metadata) << ",\n  \"wakeup_latency\": " << SummaryJson(s.wakeup_total)
     << ",\n  \"compute_time\": " << SummaryJson(s.compute_total)
     << ",\n  \"command_dds_back\": " << SummaryJson(s.command_dds_back)
     << ",\n  \"command_wait\": " << SummaryJson(s.command_wait)
     << ",\n  \"frame_to_command\": " << SummaryJson(s.frame_to_command)
     << ",\n  \"frame_sampled_to_sent\": " << SummaryJson(s.frame_sampled_to_sent)
     << ",\n  \"loop_delay\": " << SummaryJson(s.loop_delay)
     << ",\n  \"apply_mode\": \"" << sim::ToString(o.loop.apply) << "\""
     << ",\n  \"fc_compute\": " << rt::JsonQuote(o.loop.fc_compute.Describe())
     << ",\n  \"virtual_delay\": " << rt::JsonQuote(o.loop.virtual_delay.Describe())
     << ",\n  \"commands_stale\": " << s.commands_stale << ",\n  \"commands_overflow\": " << s.commands_overflow
     << ",\n  \"virtual_lost\": " << s.virtual_lost << ",\n  \"commands_refused\": {\"total\": " << RefusedTotal(s);
  for (int i = 0; i < kCommandRejectReasons; ++i)
    os << ", \"" << ToString(static_cast<CommandReject>(i)) << "\": " << s.commands_rejected[static_cast<size_t>(i)];
  os << "},\n  \"command_writer_changes\": " << r.command_writer_changes << ",\n  \"failsafe\": {\"action\": \""
     << ToString(o.loop.failsafe) << "\", \"stale_after_periods\": " << o.loop.stale_after_periods
     << ", \"stale_events\": " << s.stale_events << ", \"stale_periods\": " << s.failsafe_periods
     << ", \"longest_ms\": " << double(s.failsafe_longest_periods) / s.rate_hz * 1e3
     << ", \"first_s\": " << s.failsafe_first_s << ", \"stale_at_end\": " << (s.failsafe_engaged ? "true" : "false")
     << ", \"stopped_run\": " << (s.stopped_by_failsafe ? "true" : "false") << "}";
  if (r.metrics_valid) {
    os << ",\n  \"tracking\": {\"rms_q\": [" << r.metrics.rms_q[0] << ", " << r.metrics.rms_q[1] << ", "
       << r.metrics.rms_q[2] << "], \"rms_q_mean\": " << r.metrics.rms_q_mean << ", \"mu\": [" << r.metrics.mu[0]
       << ", " << r.metrics.mu[1] << ", " << r.metrics.mu[2] << "], \"mu_mean\": " << r.metrics.mu_mean
       << ", \"ground_contact_in_flight\": " << (r.touched_ground_in_flight ? "true" : "false") << "}";
    // To the last bit, for comparisons with the batch replay.
    char exact[512];
    std::snprintf(exact, sizeof exact, "%.17g %.17g %.17g %.17g %.17g %.17g", r.metrics.rms_q[0], r.metrics.rms_q[1],
                  r.metrics.rms_q[2], r.metrics.mu[0], r.metrics.mu[1], r.metrics.mu[2]);
    os << ",\n  \"tracking_exact\": \"" << exact << "\"";
  }
  os << ",\n  \"overruns\": " << s.overruns
     << ",\n  \"missed_deadlines\": " << s.missed_deadlines << ",\n  \"lockstep_timeouts\": " << s.command_timeouts
     << ",\n  \"frames_dropped\": " << s.frames_dropped << ",\n  \"states_dropped\": " << s.states_dropped << ",\n  \"commands_received\": " << s.commands_received
     << ",\n  \"no_command_steps\": " << s.no_command_steps << ",\n  \"command_age_hist\": [";
  for (int i = 0; i < kCommandAgeBins; ++i) os << (i ? ", " : "") << s.command_age_hist[static_cast<size_t>(i)];
  os << "],\n  \"frames_published\": " << r.frames_published << ",\n  \"states_published\": " << r.states_published
     << ",\n  \"commands_taken\": " << r.commands_taken << ",\n  \"commands_dds_stamped\": " << r.commands_dds_stamped
     << ",\n  \"summaries\": " << r.summaries
     << ",\n  \"summary_every_s\": " << double(o.loop.summary_period_steps) / s.rate_hz
     << ",\n  \"truth_rotations\": " << r.truth_rotations << ",\n  \"truth_rows_written\": " << r.truth_rows_written
     << ",\n  \"truth_rows_lost\": " << r.truth_rows_lost << ",\n  \"truth_rows_on_disk\": " << r.truth_rows_on_disk
     << ",\n  \"truth_write_error\": " << rt::JsonQuote(r.truth_write_error)
     << ",\n  \"summary_lines_lost\": " << r.summary_lines_lost
     << ",\n  \"rows_lost\": " << (r.lost_rows() ? "true" : "false");
  os << ",\n  \"dds\": {\"rig\": " << rt::JsonQuote(o.dds.rig_name) << ", \"domain\": " << o.dds.domain_id
     << ", \"partition\": " << rt::JsonQuote(o.dds.partition)
     << ", \"qos_file\": " << rt::JsonQuote(o.dds.qos_file) << ", \"qos_profile\": \""
     << (o.loop.mode == Mode::kLockstep ? "lockstep (periodic, reliable)" : "periodic") << "\""
     << ", \"shared_memory\": " << (o.dds.shared_memory ? "true" : "false") << "}";
  if (o.loop.sim.repeat_maneuver) {
    const RepetitionStats& rs = r.repetitions;
    const double v = rs.valid > 0 ? double(rs.valid) : 1.0;
    os << ",\n  \"repetitions\": {\"completed\": " << rs.completed << ", \"valid\": " << rs.valid
       << ", \"ground_contact\": " << rs.ground_contact << ", \"rms_q_mean_avg\": " << rs.rms_q_mean_sum / v
       << ", \"rms_q_mean_worst\": " << rs.rms_q_mean_worst << ", \"mu_mean_avg\": " << rs.mu_mean_sum / v
       << ", \"mu_mean_worst\": " << rs.mu_mean_worst << "}";
  }
  // The whole wake-up distribution (non-empty buckets: lower bound, width,
  // count), for plots beside cyclictest's.
  os << ",\n  \"wakeup_hist\": [";
  bool first = true;
  for (size_t i = 0; i < rt::LatencyHistogram::kBucketCount; ++i) {
    if (r.wakeup_hist.bucket(i) == 0) continue;
    os << (first ? "" : ", ") << "[" << rt::LatencyHistogram::BucketLowerNs(i) << ", "
       << rt::LatencyHistogram::BucketWidthNs(i) << ", " << r.wakeup_hist.bucket(i) << "]";
    first = false;
  }
  os << "]\n}\n";
  return os.str();
}

}  // namespace xvert::sim::node
