// The simulator node: the real-time loop (rt_loop.hpp) on a SCHED_FIFO
// thread (loop_thread.hpp), and around it the non-real-time threads that
// talk DDS (node_dds.hpp; where they run: thread_placement.hpp):
//   publisher   frames, ground truth and loop statistics out (woken by the
//               loop through a futex, never the other way round), and from
//               them the ground-truth CSV (truth_recorder.hpp), the tracking
//               metrics (tracking_recorder.hpp), the live lines
//               (live_lines.hpp) and the soak summaries (soak_summary.hpp)
//               (publisher.hpp)
//   subscriber  actuator commands in, through a lock-free queue
//               (command_intake.hpp)
//   responder   optional: an in-process DDS flight controller that answers
//               each frame with a command over real DDS (lockstep tests, and
//               a HITL loop without a hil_server) (responder.hpp)
// The end-of-run report: report.cpp.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "rt_loop.hpp"
#include "xvert/sim/metrics.hpp"
#include "xvert/dds/participant.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert/rt/run_metadata.hpp"

namespace xvert::sim::node {

struct NodeOptions {
  RtLoop::Config loop;
  rt::RealtimeRequest realtime;     // for the loop thread
  int cpu_dma_latency_us = 0;       // PM QoS wake-up latency held during the run; -1: none
  bool clock_paced = true;          // SIL/HITL: absolute-deadline timer; lockstep is never paced
  dds::DdsConfig dds;
  int wait_for_readers = 0;         // frame readers to wait for before the first step
  double wait_timeout_s = 10.0;
  double rejoin_after_s = 0.0;      // too few readers this long: a new participant (0: never)
  bool responder = false;
  ctrl::FlightControllerParams responder_fc;
  int publisher_cpu = -1;           // pin the DDS threads (-1: leave to the scheduler)
  int dds_priority = 0;             // the DDS threads' SCHED_FIFO priority (0: SCHED_OTHER)
  std::string truth_csv_path;       // ground truth per step, written by the publisher thread
  std::uint64_t truth_max_bytes = 0;  // rotate the ground-truth CSV at this size (0: never; soak runs)
  int truth_keep = 4;                 // rotated ground-truth files kept (truth.csv.1 ...)
  bool keep_truth = false;          // also return it in NodeResult (tests)
  bool progress = true;             // one line per stats period on stderr (the summaries replace it when on)
  std::string config_hash;
  std::string report_json_path;
  // Soak summaries (loop.summary_period_steps > 0): a text line on stderr
  // and a JSON line here (may be empty) per window, and per repetition of a
  // repeating maneuver.
  std::string summary_jsonl_path;
  // After the loop ends, keep taking commands this long, so that the count
  // of commands taken covers every frame's (soak accounting).
  double linger_s = 0.0;
};

// Tracking metrics (62)-(63) of the repetitions of a repeating maneuver.
struct RepetitionStats {
  std::uint64_t completed = 0;     // repetitions flown to their end
  std::uint64_t valid = 0;         // ... with their metrics (no ground-truth sample lost)
  std::uint64_t ground_contact = 0;  // ... that touched the ground in flight
  double rms_q_mean_sum = 0.0, mu_mean_sum = 0.0;
  double rms_q_mean_worst = 0.0, mu_mean_worst = 0.0;
  TrackingMetrics last;
};

struct NodeResult {
  bool ok = false;
  std::string error;                // one line when !ok
  bool dds_priority_granted = false;  // the DDS threads run SCHED_FIFO at dds_priority
  int dds_rejoins = 0;              // participants made again while waiting for readers
  LoopStatsPod stats;               // cumulative, at the end
  rt::RealtimeGrant grant;
  int cpu_dma_latency_us = -1;      // the PM QoS request in force (-1: none)
  rt::RunMetadata metadata;
  std::uint64_t frames_published = 0;
  std::uint64_t states_published = 0;
  std::uint64_t responder_commands = 0;
  std::uint64_t commands_taken = 0;   // from DDS by the subscriber (linger_s included)
  std::uint64_t commands_dds_stamped = 0;  // ... whose time is DDS's reception stamp (else: when taken)
  std::uint64_t command_writer_changes = 0;  // a restarted server's writer pinned in the dead one's place
  std::uint64_t summaries = 0;        // soak summary windows written
  std::uint64_t truth_rotations = 0;
  std::uint64_t truth_rows_written = 0;
  std::uint64_t truth_rows_lost = 0;     // failed or short writes (a full disk), undone: counted
  std::uint64_t truth_rows_on_disk = 0;  // in the CSV and its rotated files still kept
  std::string truth_write_error;         // the first failure's reason
  std::uint64_t summary_lines_lost = 0;
  // Rows lost on the way to the files (a full queue or a failed write):
  // the run is not complete, and rt_sim's exit status says so.
  // (Ground-truth samples the publisher queue could not take are lost rows
  // only when a CSV was asked for: truth_csv.)
  bool truth_csv = false;
  bool lost_rows() const {
    return truth_rows_lost > 0 || summary_lines_lost > 0 || (truth_csv && stats.states_dropped > 0);
  }
  RepetitionStats repetitions;        // repeating maneuver only
  rt::LatencyHistogram wakeup_hist;   // the whole run's wake-up latency, for plots
  bool interrupted = false;         // stopped by the stop flag (SIGINT/SIGTERM)
  std::vector<StatePod> truth;      // when keep_truth
  // Tracking metrics (62)-(63) of the flight, from the ground truth, when
  // the run covered the metric window.
  bool metrics_valid = false;
  TrackingMetrics metrics;
  bool touched_ground_in_flight = false;
};

// Runs to the end of the maneuver (or max_steps), or until *stop becomes
// true. Never throws.
NodeResult RunNode(const NodeOptions& o, const std::atomic<bool>* stop);

// The end-of-run report, human-readable and as JSON.
std::string FormatReport(const NodeOptions& o, const NodeResult& r);
std::string ReportJson(const NodeOptions& o, const NodeResult& r);

}  // namespace xvert::sim::node
