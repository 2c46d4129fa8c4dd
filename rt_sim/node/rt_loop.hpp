// The real-time step of the simulator node: one control period.
//
//   SIL and lockstep, at frame k:
//     1. sample the sensors and the reference at x_k (Simulator::Sense) and
//        hand the frame to the publisher thread (lock-free queue, no DDS)
//     2. the command for frame k, and when it reaches the plant:
//          SIL       the portable flight controller, in this thread, at
//                    t_k + the FC's modelled compute time (none: t_k)
//          lockstep  wait, with a timeout, for the command answering frame
//                    k; it reaches the plant at t_k + compute + a virtual
//                    link delay (none: t_k), the batch replay's rule
//     3. integrate [t_k, t_k+1) with the commands in force, piecewise
//        (command_timeline.hpp), and hand the ground truth over
//   HITL, at frame k: the commands that arrived during [t_k-1, t_k) are
//   known only now, each with its reception time on CLOCK_MONOTONIC, so the
//   period that just ended is integrated first (3, for k-1), then frame k
//   is sampled and sent (1). A command received at R takes effect at
//   t_j + (R - D_j), D_j the wall-clock deadline of frame j, the period it
//   arrived in (ApplyMode::kArrival), or at the next frame (kNextFrame).
//   So a run of N periods takes N + 1 steps in HITL, the last one only
//   integrating.
//   Once per stats period: the loop statistics.
//
// Configure (the constructor) allocates; Step() is real-time safe: no
// allocation, no lock, no system call but the monotonic clock, a futex wake
// of the publisher and, in lockstep only, short sleeps while it waits.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <random>

#include "command_check.hpp"
#include "command_path_watch.hpp"
#include "messages.hpp"
#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/rt/hand_off.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/periodic_timer.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert/rt/spsc_queue.hpp"
#include "xvert/sim/command_timeline.hpp"
#include "xvert/sim/delay_model.hpp"
#include "xvert/sim/simulator.hpp"

namespace xvert::sim::node {

enum class Mode : std::uint8_t { kSil, kHitl, kLockstep };
const char* ToString(Mode m);

class RtLoop {
 public:
  struct Config {
    Mode mode = Mode::kSil;
    SimulatorSetup sim;
    ctrl::FlightControllerParams fc;           // the SIL controller
    std::uint32_t run_id = 1;
    std::int64_t lockstep_timeout_ns = 100'000'000;
    std::int64_t lockstep_poll_ns = 20'000;    // sleep between queue polls while waiting
    std::int64_t stats_period_steps = 200;     // once a second at 200 Hz
    std::int64_t max_steps = 0;                // 0: the maneuver's length (repeating: no end)
    // Soak summaries: every this many steps a snapshot with summary = true
    // carries the distributions of the window since the previous one
    // (0: none).
    std::int64_t summary_period_steps = 0;
    // How a command takes effect: at its arrival instant, or at the next
    // frame (command_timeline.hpp).
    ApplyMode apply = ApplyMode::kArrival;
    // SIL and lockstep: the flight controller's own step time, drawn once
    // per frame (its loss is ignored); lockstep: the link's delay, drawn
    // once per frame, a lost draw meaning the command never arrives. The
    // same models and seeds as the batch replay's (SilSetup) give the same
    // flight bit for bit.
    DelayModel fc_compute;
    std::uint64_t fc_compute_seed = 11;
    DelayModel virtual_delay;
    std::uint64_t virtual_delay_seed = 7;
    // HITL and lockstep: the command path is stale when no new command has
    // taken effect for more than this many periods, and then the failsafe
    // acts (command_path_watch.hpp). Hold: report only.
    std::int64_t stale_after_periods = 2;
    FailsafeAction failsafe = FailsafeAction::kHold;
  };

  static constexpr std::size_t kQueueCapacity = 1024;
  using FrameQueue = rt::SpscQueue<FramePod, kQueueCapacity>;
  using StateQueue = rt::SpscQueue<StatePod, kQueueCapacity>;
  using CommandQueue = rt::SpscQueue<CommandPod, kQueueCapacity>;
  using StatsQueue = rt::SpscQueue<LoopStatsPod, 16>;

  // Returns with error() set when the SIL controller rejects its parameters.
  explicit RtLoop(const Config& c);
  const char* error() const { return error_; }

  // Records what the real-time set-up obtained, for every report.
  void SetGrant(const rt::RealtimeGrant& g);

  // One period. `tick` is the timer's wake-up (nullptr in lockstep, which has
  // no clock). Returns false once the run is complete. Real-time safe.
  bool Step(const rt::PeriodicTimer::Tick* tick);

  // Producer side of frames_out/states_out/stats_out and consumer side of
  // commands_in belong to the thread that calls Step().
  FrameQueue& frames_out() { return frames_; }
  StateQueue& states_out() { return states_; }
  StatsQueue& stats_out() { return stats_; }
  CommandQueue& commands_in() { return commands_; }
  // Notified after the period's pushes; the publisher waits on it
  // (xvert/rt/hand_off.hpp: the queues above and this signal are the hand-off).
  rt::HandOffSignal& publish_signal() { return publish_signal_; }

  LoopStatsPod Snapshot() const;  // cumulative statistics so far
  // The snapshot that closes the current summary window (summary = true),
  // and a new window. For the last, partial window once the loop thread has
  // ended (the caller is then the stats queue's producer).
  LoopStatsPod CloseSummaryWindow();
  const rt::LatencyHistogram& wakeup_total() const { return wakeup_total_; }
  const rt::LatencyHistogram& compute_total() const { return compute_total_; }
  const rt::LatencyHistogram& loop_delay_total() const { return loop_delay_total_; }
  const Simulator& simulator() const { return sim_; }
  std::int64_t steps() const { return steps_; }
  std::int64_t total_steps() const { return total_steps_; }
  std::int64_t period_ns() const { return period_ns_; }
  const Config& config() const { return cfg_; }

 private:
  // Commands in flight to the plant: a lockstep virtual delay of up to
  // about 0.6 s at 200 Hz, far more than any HITL period receives.
  using Timeline = CommandTimeline<CommandPod, 128>;

  void SenseAndPublish(std::int64_t anchor_ns);
  void TakeSilCommand();
  void TakeLockstepCommand();
  // HITL: every command received so far onto the timeline, each at the
  // simulation time of its reception; anchor_ns is this frame's deadline.
  void DrainReceived(std::int64_t anchor_ns);
  // [t_k, t_k+1) for the frame last sensed: pieces, plant, ground truth.
  void IntegratePeriod(std::int64_t now_ns);
  void AddToTimeline(const CommandPod& c, double arrive_s);
  // The run id of frame k: Config::run_id, plus the repetition of a soak
  // (each is a new flight; simulator.hpp, repeat_maneuver).
  std::uint32_t RunIdOf(std::int64_t k) const;
  // CheckCommand (command_check.hpp), counting what it refuses.
  bool AcceptCommand(const CommandPod& c);
  void Notify();
  void PublishStats(bool close_summary);

  Config cfg_;
  const char* error_ = nullptr;
  Simulator sim_;
  ctrl::FlightController fc_;
  std::int64_t total_steps_ = 0;
  std::int64_t steps_ = 0;
  double rate_hz_ = 0.0;
  std::int64_t period_ns_ = 0;

  FrameQueue frames_;
  StateQueue states_;
  CommandQueue commands_;
  StatsQueue stats_;
  rt::HandOffSignal publish_signal_;

  CommandPathWatch watch_;
  PlantInput failsafe_input_;  // hover: both motors at tau_t,0; motors off: zero
  bool event_pending_ = false;  // the path went stale or recovered: statistics now, not in a second

  Timeline timeline_;
  std::array<Timeline::Segment, Timeline::kMaxSegments> segments_;
  std::array<InputPiece, Timeline::kMaxSegments> pieces_;
  std::mt19937_64 compute_rng_, delay_rng_;
  // The frame sensed last and not yet integrated past.
  bool frame_pending_ = false;
  const SensedStep* sensed_ = nullptr;  // the simulator's, valid until its next Sense()
  std::int64_t frame_anchor_ns_ = 0;  // its wall-clock instant (the deadline)
  std::int64_t frame_send_ns_ = 0;
  std::int64_t last_sent_seq_ = -1;

  rt::LatencyHistogram wakeup_window_;
  rt::LatencyHistogram wakeup_total_;
  rt::LatencyHistogram compute_total_;
  rt::LatencyHistogram command_dds_back_;
  rt::LatencyHistogram command_wait_;
  rt::LatencyHistogram frame_to_command_;
  rt::LatencyHistogram frame_sampled_to_sent_;
  // Frame sampled -> its command taking effect in the plant, per command.
  rt::LatencyHistogram loop_delay_total_;
  // The current soak-summary window (summary_period_steps).
  rt::LatencyHistogram wakeup_summary_, compute_summary_, frame_to_command_summary_, loop_delay_summary_;
  LoopStatsPod counters_;  // counts and grant; summaries filled on snapshot
};

}  // namespace xvert::sim::node
