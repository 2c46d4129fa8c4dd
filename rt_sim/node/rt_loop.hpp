// The real-time step of the simulator node: one control period.
//
//   1. sample the sensors and the reference (Simulator::Sense)
//   2. hand the frame to the publisher thread (lock-free queue, no DDS here)
//   3. take the command to apply:
//        SIL       the portable flight controller, in this thread, no delay
//        HITL      the newest command received (zero-order hold)
//        lockstep  wait, with a timeout, for the command answering this frame
//   4. integrate the plant over the period with it (Simulator::Apply)
//   5. hand the ground truth over; once per stats period, the loop statistics
//
// Configure (the constructor) allocates; Step() is real-time safe: no
// allocation, no lock, no system call but the monotonic clock, a futex wake
// of the publisher and, in lockstep only, short sleeps while it waits.
#pragma once

#include <atomic>
#include <cstdint>

#include "messages.hpp"
#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/rt/latency_histogram.hpp"
#include "xvert/rt/periodic_timer.hpp"
#include "xvert/rt/realtime.hpp"
#include "xvert/rt/spsc_queue.hpp"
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
  // Bumped after every push; the publisher waits on it.
  std::atomic<std::uint32_t>& publish_signal() { return publish_signal_; }

  LoopStatsPod Snapshot() const;  // cumulative statistics so far
  // The snapshot that closes the current summary window (summary = true),
  // and a new window. For the last, partial window once the loop thread has
  // ended (the caller is then the stats queue's producer).
  LoopStatsPod CloseSummaryWindow();
  const rt::LatencyHistogram& wakeup_total() const { return wakeup_total_; }
  const rt::LatencyHistogram& compute_total() const { return compute_total_; }
  const Simulator& simulator() const { return sim_; }
  std::int64_t steps() const { return steps_; }
  std::int64_t total_steps() const { return total_steps_; }
  const Config& config() const { return cfg_; }

 private:
  void DrainCommands(std::int64_t k);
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
  std::atomic<std::uint32_t> publish_signal_{0};

  bool have_command_ = false;
  CommandPod command_;
  rt::LatencyHistogram wakeup_window_;
  rt::LatencyHistogram wakeup_total_;
  rt::LatencyHistogram compute_total_;
  rt::LatencyHistogram command_dds_back_;
  rt::LatencyHistogram command_wait_;
  rt::LatencyHistogram frame_to_command_;
  // The current soak-summary window (summary_period_steps).
  rt::LatencyHistogram wakeup_summary_, compute_summary_, frame_to_command_summary_;
  std::uint64_t last_measured_seq_ = UINT64_MAX;
  LoopStatsPod counters_;  // counts and grant; summaries filled on snapshot
};

}  // namespace xvert::sim::node
