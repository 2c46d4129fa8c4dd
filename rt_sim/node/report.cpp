// The end-of-run report (node.hpp: FormatReport, ReportJson), section by
// section, each the same in both forms.
#include <cinttypes>
#include <cstdio>
#include <sstream>

#include "node.hpp"
#include "xvert/rt/latency_json.hpp"

namespace xvert::sim::node {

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

std::uint64_t RefusedTotal(const LoopStatsPod& s) {
  std::uint64_t n = 0;
  for (const std::uint64_t c : s.commands_rejected) n += c;
  return n;
}

// The run, where and how it ran.
void HeaderText(std::ostream& os, const NodeOptions& o, const NodeResult& r) {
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
  if (r.dds_rejoins > 0) os << ", DDS participant made again " << r.dds_rejoins << "x (readers missing)";
  os << "\n";
  os << "  host " << r.metadata.hostname << ", kernel " << r.metadata.kernel_release << ", preemption "
     << r.metadata.preemption << ", governor " << r.metadata.cpu_governor << ", config " << o.config_hash << "\n";
}

// The loop's own timing, and the commands it received.
void LoopText(std::ostream& os, const LoopStatsPod& s) {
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
}

// How commands took effect; HITL and lockstep: what was refused, the
// failsafe, and the loop delay in its parts.
void CommandPathText(std::ostream& os, const NodeOptions& o, const NodeResult& r) {
  const LoopStatsPod& s = r.stats;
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
}

// The tracking metrics (62)-(63) of the flight, or of the soak's repetitions.
void TrackingText(std::ostream& os, const NodeOptions& o, const NodeResult& r) {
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
}

// What reached the files and DDS.
void OutputText(std::ostream& os, const NodeOptions& o, const NodeResult& r) {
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
}

// JSON: the run, where and how it ran, and the distributions.
void HeaderJson(std::ostream& os, const NodeOptions& o, const NodeResult& r) {
  const LoopStatsPod& s = r.stats;
  os << "{\n  \"mode\": \"" << ToString(o.loop.mode) << "\",\n  \"rate_hz\": " << s.rate_hz
     << ",\n  \"steps\": " << s.steps << ",\n  \"sim_time_s\": " << s.sim_time_s
     << ",\n  \"interrupted\": " << (r.interrupted ? "true" : "false")
     << ",\n  \"realtime\": " << (s.realtime ? "true" : "false") << ",\n  \"priority\": " << s.priority
     << ",\n  \"cpu\": " << s.cpu << ",\n  \"dds_cpu\": " << o.publisher_cpu
     << ",\n  \"dds_priority\": " << (r.dds_priority_granted ? o.dds_priority : 0)
     << ",\n  \"dds_rejoins\": " << r.dds_rejoins
     << ",\n  \"cpu_dma_latency_us\": " << r.cpu_dma_latency_us << ",\n  \"realtime_note\": " << rt::JsonQuote(r.grant.note)
     << ",\n  \"config_hash\": " << rt::JsonQuote(o.config_hash)
     << ",\n  \"metadata\": " << rt::ToJson(r.metadata) << ",\n  \"wakeup_latency\": " << rt::LatencyJson(s.wakeup_total)
     << ",\n  \"compute_time\": " << rt::LatencyJson(s.compute_total)
     << ",\n  \"command_dds_back\": " << rt::LatencyJson(s.command_dds_back)
     << ",\n  \"command_wait\": " << rt::LatencyJson(s.command_wait)
     << ",\n  \"frame_to_command\": " << rt::LatencyJson(s.frame_to_command)
     << ",\n  \"frame_sampled_to_sent\": " << rt::LatencyJson(s.frame_sampled_to_sent)
     << ",\n  \"loop_delay\": " << rt::LatencyJson(s.loop_delay);
}

// JSON: how commands took effect, what was refused, the failsafe.
void CommandPathJson(std::ostream& os, const NodeOptions& o, const NodeResult& r) {
  const LoopStatsPod& s = r.stats;
  os << ",\n  \"apply_mode\": \"" << sim::ToString(o.loop.apply) << "\""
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
}

// JSON: the flight's tracking metrics, when the run covered their window.
void TrackingJson(std::ostream& os, const NodeResult& r) {
  if (!r.metrics_valid) return;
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

// JSON: the loop's counts, and what reached DDS and the files.
void CountsJson(std::ostream& os, const NodeOptions& o, const NodeResult& r) {
  const LoopStatsPod& s = r.stats;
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
}

// JSON: the DDS set-up, the soak's repetitions, and the whole wake-up
// distribution (non-empty buckets: lower bound, width, count), for plots
// beside cyclictest's.
void TailJson(std::ostream& os, const NodeOptions& o, const NodeResult& r) {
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
  os << ",\n  \"wakeup_hist\": [";
  bool first = true;
  for (size_t i = 0; i < rt::LatencyHistogram::kBucketCount; ++i) {
    if (r.wakeup_hist.bucket(i) == 0) continue;
    os << (first ? "" : ", ") << "[" << rt::LatencyHistogram::BucketLowerNs(i) << ", "
       << rt::LatencyHistogram::BucketWidthNs(i) << ", " << r.wakeup_hist.bucket(i) << "]";
    first = false;
  }
  os << "]\n}\n";
}

}  // namespace

std::string FormatReport(const NodeOptions& o, const NodeResult& r) {
  std::ostringstream os;
  HeaderText(os, o, r);
  LoopText(os, r.stats);
  CommandPathText(os, o, r);
  TrackingText(os, o, r);
  OutputText(os, o, r);
  return os.str();
}

std::string ReportJson(const NodeOptions& o, const NodeResult& r) {
  std::ostringstream os;
  HeaderJson(os, o, r);
  CommandPathJson(os, o, r);
  TrackingJson(os, r);
  CountsJson(os, o, r);
  TailJson(os, o, r);
  return os.str();
}

}  // namespace xvert::sim::node
