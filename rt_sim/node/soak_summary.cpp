#include "soak_summary.hpp"

#include <cerrno>
#include <cinttypes>
#include <cstring>
#include <sstream>

#include "summary_json.hpp"
#include "xvert/rt/clock.hpp"

namespace xvert::sim::node {

bool SoakSummary::Open(const NodeOptions& o, std::string* error) {
  if (o.loop.summary_period_steps <= 0 || o.summary_jsonl_path.empty()) return true;
  jsonl_ = std::fopen(o.summary_jsonl_path.c_str(), "w");
  if (jsonl_) return true;
  *error = o.summary_jsonl_path + ": cannot open for writing";
  return false;
}

void SoakSummary::Start() { t0_ns_ = last_ns_ = rt::MonotonicNs(); }

void SoakSummary::Close() {
  if (jsonl_) std::fclose(jsonl_);
  jsonl_ = nullptr;
}

void SoakSummary::Finish(NodeResult* r) {
  Close();
  r->summary_lines_lost = lines_lost_;
}

std::string SoakSummary::Counts(const LoopStatsPod& c, const LoopStatsPod& p, std::uint64_t frames,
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

void SoakSummary::Write(const LoopStatsPod& st, bool final_window, std::uint64_t frames, std::uint64_t taken,
                        const RepetitionStats& reps) {
  const std::int64_t now = rt::MonotonicNs();
  const rt::ProcessMemory mem = rt::ReadProcessMemory();
  PrintLine(st, final_window, frames, reps, now, mem);
  if (jsonl_) Put(JsonLine(st, final_window, frames, taken, reps, now, mem));
  ++index_;
  last_ns_ = now;
  prev_ = st;
  prev_frames_ = frames;
  prev_taken_ = taken;
}

void SoakSummary::PrintLine(const LoopStatsPod& st, bool final_window, std::uint64_t frames,
                            const RepetitionStats& reps, std::int64_t now, const rt::ProcessMemory& mem) const {
  const double age0 = st.steps > prev_.steps ? 100.0 * double(st.command_age_hist[0] - prev_.command_age_hist[0]) /
                                                   double(st.steps - prev_.steps)
                                             : 0.0;
  std::fprintf(stderr,
               "[rt_sim] summary %" PRIu64 "%s: %.0f s, steps %" PRIu64 " (total %" PRIu64 "), frames %" PRIu64
               ", commands %" PRIu64 ", timeouts %" PRIu64 ", overruns %" PRIu64 ", missed %" PRIu64
               " | wake-up [us] window p50 %.0f p99 %.0f p99.9 %.0f max %.0f, total p99 %.0f max %.0f | frame->command "
               "p50 %.0f p99 %.0f | loop delay p50 %.0f p99 %.0f | age 0: %.1f %% | RSS %.1f MiB | repetitions %" PRIu64 "\n",
               index_, final_window ? " (final)" : "", double(now - last_ns_) * 1e-9, st.steps - prev_.steps, st.steps,
               frames - prev_frames_, st.commands_received - prev_.commands_received,
               st.command_timeouts - prev_.command_timeouts, st.overruns - prev_.overruns,
               st.missed_deadlines - prev_.missed_deadlines, double(st.wakeup_summary_window.p50_ns) * 1e-3,
               double(st.wakeup_summary_window.p99_ns) * 1e-3, double(st.wakeup_summary_window.p999_ns) * 1e-3,
               double(st.wakeup_summary_window.max_ns) * 1e-3, double(st.wakeup_total.p99_ns) * 1e-3,
               double(st.wakeup_total.max_ns) * 1e-3, double(st.frame_to_command_summary_window.p50_ns) * 1e-3,
               double(st.frame_to_command_summary_window.p99_ns) * 1e-3,
               double(st.loop_delay_summary_window.p50_ns) * 1e-3, double(st.loop_delay_summary_window.p99_ns) * 1e-3,
               age0, double(mem.rss_kib) / 1024.0,
               reps.completed);
}

std::string SoakSummary::JsonLine(const LoopStatsPod& st, bool final_window, std::uint64_t frames,
                                  std::uint64_t taken, const RepetitionStats& reps, std::int64_t now,
                                  const rt::ProcessMemory& mem) const {
  const LoopStatsPod zero{};
  std::ostringstream os;
  os.precision(9);
  os << "{\"process\": \"rt_sim\", \"type\": \"summary\", \"index\": " << index_
     << ", \"final\": " << (final_window ? "true" : "false") << ", \"unix_s\": " << std::fixed
     << double(rt::RealtimeNs()) * 1e-9 << std::defaultfloat
     << ", \"elapsed_s\": " << double(now - t0_ns_) * 1e-9 << ", \"window_s\": " << double(now - last_ns_) * 1e-9
     << ", \"sim_time_s\": " << st.sim_time_s << ", \"rss_kib\": " << mem.rss_kib
     << ", \"hwm_kib\": " << mem.hwm_kib << ",\n \"window\": {"
     << Counts(st, prev_, frames - prev_frames_, taken - prev_taken_)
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
  return line;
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
  if (!jsonl_) return;
  std::ostringstream os;
  os << "{\"process\": \"rt_sim\", \"type\": \"repetition\", \"repetition\": " << rep
     << ", \"unix_s\": " << std::fixed << double(rt::RealtimeNs()) * 1e-9 << std::defaultfloat
     << ", \"valid\": " << (valid ? "true" : "false") << ", \"rms_q\": [" << m.rms_q[0] << ", " << m.rms_q[1]
     << ", " << m.rms_q[2] << "], \"rms_q_mean\": " << m.rms_q_mean << ", \"mu\": [" << m.mu[0] << ", " << m.mu[1]
     << ", " << m.mu[2] << "], \"mu_mean\": " << m.mu_mean
     << ", \"ground_contact_in_flight\": " << (touched ? "true" : "false") << "}\n";
  Put(os.str());
}

void SoakSummary::Put(const std::string& line) {
  const bool ok = std::fputs(line.c_str(), jsonl_) >= 0 && std::fflush(jsonl_) == 0;
  if (ok) return;
  if (++lines_lost_ == 1) std::fprintf(stderr, "[rt_sim] soak summaries: LINES ARE BEING LOST: %s\n", std::strerror(errno));
  std::clearerr(jsonl_);
}

}  // namespace xvert::sim::node
