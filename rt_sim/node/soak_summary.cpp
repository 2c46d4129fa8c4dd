#include "soak_summary.hpp"

#include <array>
#include <cinttypes>
#include <cstdio>
#include <sstream>

#include "xvert/rt/clock.hpp"

namespace xvert::sim::node {

bool SoakSummary::Open(const NodeOptions& o, std::string* error) {
  if (o.loop.summary_period_steps <= 0) return true;
  return lines_.Open(o.summary_jsonl_path, error);
}

void SoakSummary::Start() { lines_.Start(rt::MonotonicNs()); }

void SoakSummary::Close() { lines_.Close(); }

void SoakSummary::Finish(NodeResult* r) {
  Close();
  r->summary_lines_lost = lines_.lines_lost();
}

void SoakSummary::Write(const LoopStatsPod& st, bool final_window, std::uint64_t frames, std::uint64_t taken,
                        const RepetitionStats& reps) {
  const std::int64_t now = rt::MonotonicNs();
  const rt::SoakCount counts[] = {
      {"steps", &st.steps},
      {"frames_published", &frames},
      {"commands_taken", &taken},
      {"commands_received", &st.commands_received},
      {"no_command_steps", &st.no_command_steps},
      {"command_timeouts", &st.command_timeouts},
      {"overruns", &st.overruns},
      {"missed_deadlines", &st.missed_deadlines},
      {"frames_dropped", &st.frames_dropped},
      {"states_dropped", &st.states_dropped},
      {"command_age_hist", st.command_age_hist.data(), kCommandAgeBins},
  };
  const rt::SoakDistribution dists[] = {
      {"wakeup", st.wakeup_summary_window, st.wakeup_total},
      {"compute", st.compute_summary_window, st.compute_total},
      {"frame_to_command", st.frame_to_command_summary_window, st.frame_to_command},
      {"loop_delay", st.loop_delay_summary_window, st.loop_delay},
  };
  const rt::SoakNumber head[] = {{"sim_time_s", st.sim_time_s}};
  std::ostringstream tail;
  tail.precision(9);
  tail << "\"repetitions\": {\"completed\": " << reps.completed << ", \"valid\": " << reps.valid
       << ", \"ground_contact\": " << reps.ground_contact << ", \"last_rms_q_mean\": " << reps.last.rms_q_mean
       << ", \"last_mu_mean\": " << reps.last.mu_mean << ", \"worst_rms_q_mean\": " << reps.rms_q_mean_worst << "}";
  const std::uint64_t index = lines_.index();
  const double window_s = lines_.window_s(now);
  lines_.Write(final_window, now, counts, dists, head, {}, tail.str().c_str());
  PrintLine(st, final_window, frames, reps, index, window_s);
  prev_ = st;
  prev_frames_ = frames;
}

void SoakSummary::PrintLine(const LoopStatsPod& st, bool final_window, std::uint64_t frames,
                            const RepetitionStats& reps, std::uint64_t index, double window_s) const {
  const double age0 = st.steps > prev_.steps ? 100.0 * double(st.command_age_hist[0] - prev_.command_age_hist[0]) /
                                                   double(st.steps - prev_.steps)
                                             : 0.0;
  std::fprintf(stderr,
               "[rt_sim] summary %" PRIu64 "%s: %.0f s, steps %" PRIu64 " (total %" PRIu64 "), frames %" PRIu64
               ", commands %" PRIu64 ", timeouts %" PRIu64 ", overruns %" PRIu64 ", missed %" PRIu64
               " | wake-up [us] window p50 %.0f p99 %.0f p99.9 %.0f max %.0f, total p99 %.0f max %.0f | frame->command "
               "p50 %.0f p99 %.0f | loop delay p50 %.0f p99 %.0f | age 0: %.1f %% | RSS %.1f MiB | repetitions %" PRIu64 "\n",
               index, final_window ? " (final)" : "", window_s, st.steps - prev_.steps, st.steps,
               frames - prev_frames_, st.commands_received - prev_.commands_received,
               st.command_timeouts - prev_.command_timeouts, st.overruns - prev_.overruns,
               st.missed_deadlines - prev_.missed_deadlines, double(st.wakeup_summary_window.p50_ns) * 1e-3,
               double(st.wakeup_summary_window.p99_ns) * 1e-3, double(st.wakeup_summary_window.p999_ns) * 1e-3,
               double(st.wakeup_summary_window.max_ns) * 1e-3, double(st.wakeup_total.p99_ns) * 1e-3,
               double(st.wakeup_total.max_ns) * 1e-3, double(st.frame_to_command_summary_window.p50_ns) * 1e-3,
               double(st.frame_to_command_summary_window.p99_ns) * 1e-3,
               double(st.loop_delay_summary_window.p50_ns) * 1e-3, double(st.loop_delay_summary_window.p99_ns) * 1e-3,
               age0, double(lines_.memory().rss_kib) / 1024.0, reps.completed);
}

void SoakSummary::WriteRepetition(std::uint64_t rep, bool valid, const TrackingMetrics& m, bool touched) {
  if (valid) {
    std::fprintf(stderr,
                 "[rt_sim] repetition %" PRIu64 ": RMS_q %.4f %.4f %.4f mean %.4f; mu %.4f %.4f %.4f mean %.4f; "
                 "ground contact in flight: %s\n",
                 rep, m.rms_q[0], m.rms_q[1], m.rms_q[2], m.rms_q_mean, m.mu[0], m.mu[1], m.mu[2], m.mu_mean,
                 touched ? "YES" : "no");
  } else {
    std::fprintf(stderr, "[rt_sim] repetition %" PRIu64 ": no metrics (a ground-truth sample was lost)\n", rep);
  }
  if (!lines_.is_open()) return;
  std::ostringstream os;
  os << "{\"process\": \"rt_sim\", \"type\": \"repetition\", \"repetition\": " << rep
     << ", \"unix_s\": " << std::fixed << double(rt::RealtimeNs()) * 1e-9 << std::defaultfloat
     << ", \"valid\": " << (valid ? "true" : "false") << ", \"rms_q\": [" << m.rms_q[0] << ", " << m.rms_q[1]
     << ", " << m.rms_q[2] << "], \"rms_q_mean\": " << m.rms_q_mean << ", \"mu\": [" << m.mu[0] << ", " << m.mu[1]
     << ", " << m.mu[2] << "], \"mu_mean\": " << m.mu_mean
     << ", \"ground_contact_in_flight\": " << (touched ? "true" : "false") << "}\n";
  const std::string line = os.str();
  lines_.Put(line.data(), line.size());
}

}  // namespace xvert::sim::node
