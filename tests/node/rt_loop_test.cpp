// The real-time step of the simulator node: it allocates nothing (10,000
// steps under the allocation counter, in each mode, with modelled delays),
// applies the newest command from its arrival instant, measures the delay
// the plant felt and the command's age, and in lockstep waits for the
// command of each frame or counts a timeout.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "rt_loop.hpp"
#include "xvert/sim/closed_loop.hpp"
#include "xvert/sim/experiment.hpp"
#include "xvert/sim/wind_io.hpp"

namespace xvert::sim::node {
namespace {

RtLoop::Config MakeConfig(Mode mode) {
  const LoadedExperiment e = LoadExperiment(DefaultExperimentConfig(XVERT_SOURCE_DIR));
  const SilSetup s = MakeSilSetup(e, ctrl::ControllerKind::kIndi, 7);
  RtLoop::Config c;
  c.mode = mode;
  c.sim = {s.vehicle, s.sensors, s.maneuver, PeriodFromFloat(e.gains.dt_s), 7, true, s.max_substep_s};
  c.fc = s.fc;
  c.run_id = 42;
  c.lockstep_timeout_ns = 2'000'000;
  c.stats_period_steps = 200;
  return c;
}

// What the DDS threads would do: empty the outgoing queues.
void DrainOutputs(RtLoop& loop) {
  FramePod f;
  StatePod s;
  LoopStatsPod st;
  while (loop.frames_out().Pop(&f)) {
  }
  while (loop.states_out().Pop(&s)) {
  }
  while (loop.stats_out().Pop(&st)) {
  }
}

CommandPod CommandFor(std::uint64_t seq, float tau) {
  CommandPod c;
  c.run_id = 42;
  c.frame_seq = seq;
  c.source = CommandSource::kFc;
  c.tau_right = c.tau_left = tau;
  return c;
}

// Wind in the node (--wind): the loop thread draws the turbulence and the
// gust without allocating, and its SIL flight is the batch flight with the
// same wind and seeds, step for step, bit for bit.
TEST(RtLoopWind, SilFliesTheBatchFlightInTheSameWindWithoutAllocating) {
  WindParams wind = LoadWind(std::string(XVERT_SOURCE_DIR) + "/config/wind/breeze.yaml");
  wind.start_s = 0.0;
  wind.gust_count = 1;
  wind.gusts[0].amplitude_ned_mps = {0.0, 0.5, 0.0};
  wind.gusts[0].length_m = 2.0;
  wind.gusts[0].start_s = 4.0;
  RtLoop::Config c = MakeConfig(Mode::kSil);
  c.sim.wind = wind;
  c.max_steps = 2000;
  auto loop = std::make_unique<RtLoop>(c);
  ASSERT_EQ(loop->error(), nullptr);
  std::vector<StatePod> states;
  std::uint64_t allocations = 0;
  for (;;) {
    bool more = false;
    {
      test_support::AllocationCounter counter;
      more = loop->Step(nullptr);
      allocations += counter.allocations();
    }
    StatePod st;
    while (loop->states_out().Pop(&st)) states.push_back(st);
    FramePod f;
    while (loop->frames_out().Pop(&f)) {
    }
    LoopStatsPod ls;
    while (loop->stats_out().Pop(&ls)) {
    }
    if (!more) break;
  }
  EXPECT_EQ(allocations, 0u);
  ASSERT_GE(states.size(), 1900u);

  const LoadedExperiment e = LoadExperiment(DefaultExperimentConfig(XVERT_SOURCE_DIR));
  SilSetup s = MakeSilSetup(e, ctrl::ControllerKind::kIndi, 7);
  s.wind = wind;
  const SilResult batch = RunSil(s);
  SilSetup still = s;
  still.wind = WindParams{};
  const SilResult calm = RunSil(still);
  std::size_t compared = 0, differs_from_calm = 0;
  for (const StatePod& st : states) {
    const auto k = static_cast<std::size_t>(std::llround(st.sim_time_s / 0.005));
    if (k >= batch.log.size()) continue;
    ASSERT_EQ(batch.log[k].t_s, st.sim_time_s);
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(batch.log[k].x[StateIndex::kP + i], st.p_ned_m[static_cast<std::size_t>(i)]) << "t " << st.sim_time_s;
      ASSERT_EQ(batch.log[k].x[StateIndex::kV + i], st.v_body_mps[static_cast<std::size_t>(i)]) << "t " << st.sim_time_s;
    }
    if (calm.log[k].x != batch.log[k].x) ++differs_from_calm;
    ++compared;
  }
  EXPECT_GE(compared, 1900u);
  EXPECT_GT(differs_from_calm, compared / 2);
}

// The counter is live in this binary: a deliberate allocation is seen.
TEST(RtLoopAllocation, CounterSeesAnAllocation) {
  test_support::AllocationCounter counter;
  std::string s(64, 'x');  // beyond the small-string buffer
  asm volatile("" : : "g"(s.data()) : "memory");
  EXPECT_GE(counter.allocations(), 1u);
}

TEST(RtLoopAllocation, SilStepAllocatesNothingOver10000Steps) {
  auto loop = std::make_unique<RtLoop>(MakeConfig(Mode::kSil));
  ASSERT_EQ(loop->error(), nullptr);
  rt::PeriodicTimer::Tick tick{0, 0, 0, 0};
  std::uint64_t allocations = 0;
  for (int k = 0; k < 10000; ++k) {
    {
      test_support::AllocationCounter counter;
      ASSERT_TRUE(loop->Step(&tick));
      allocations += counter.allocations();
    }
    if (k % 512 == 0) DrainOutputs(*loop);  // outside the counted region
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(loop->steps(), 10000);
}

TEST(RtLoopAllocation, HitlAndLockstepStepsAllocateNothing) {
  for (Mode mode : {Mode::kHitl, Mode::kLockstep}) {
    RtLoop::Config c = MakeConfig(mode);
    if (mode == Mode::kLockstep) {
      c.virtual_delay = DelayModel::Normal(0.004, 0.002, 0.01);
      c.fc_compute = DelayModel::Uniform(0.0005, 0.0015);
    }
    auto loop = std::make_unique<RtLoop>(c);
    std::uint64_t allocations = 0;
    for (std::uint64_t k = 0; k < 10000; ++k) {
      // Lockstep waits for frame k's command; in HITL frame k is sent after
      // the step integrated the period before it, so k - 1's is the newest.
      if (mode == Mode::kLockstep || k > 0) {
        ASSERT_TRUE(loop->commands_in().Push(CommandFor(mode == Mode::kLockstep ? k : k - 1, 0.5f)));
      }
      {
        test_support::AllocationCounter counter;
        ASSERT_TRUE(loop->Step(nullptr));
        allocations += counter.allocations();
      }
      if (k % 512 == 0) DrainOutputs(*loop);
    }
    EXPECT_EQ(allocations, 0u) << ToString(mode);
    EXPECT_EQ(loop->Snapshot().command_timeouts, 0u) << ToString(mode);
  }
}

TEST(RtLoop, HitlHoldsTheNewestCommandAndMeasuresItsAge) {
  auto loop = std::make_unique<RtLoop>(MakeConfig(Mode::kHitl));
  // Step 0 only samples and sends frame 0: its period is integrated at
  // step 1, with what arrived meanwhile.
  ASSERT_TRUE(loop->Step(nullptr));
  StatePod s;
  FramePod f;
  EXPECT_FALSE(loop->states_out().Pop(&s));
  ASSERT_TRUE(loop->frames_out().Pop(&f));
  EXPECT_EQ(f.seq, 0u);

  // Nothing arrived: motors off, age -1.
  ASSERT_TRUE(loop->Step(nullptr));
  ASSERT_TRUE(loop->states_out().Pop(&s));
  EXPECT_EQ(s.seq, 0u);
  EXPECT_EQ(s.command_age_steps, -1);
  EXPECT_EQ(loop->simulator().applied().tau_right, 0.0);

  // Commands for frames 1 and 0 arrive (out of order) during period 1 (the
  // test's receive stamps lie before it: from its start). The newest, frame
  // 1's, is in force, with age 0; frame 2's is refused (frame 2 is not sent
  // yet).
  ASSERT_TRUE(loop->commands_in().Push(CommandFor(1, 0.6f)));
  ASSERT_TRUE(loop->commands_in().Push(CommandFor(0, 0.3f)));
  ASSERT_TRUE(loop->commands_in().Push(CommandFor(2, 0.9f)));
  ASSERT_TRUE(loop->Step(nullptr));
  ASSERT_TRUE(loop->states_out().Pop(&s));
  EXPECT_EQ(s.seq, 1u);
  EXPECT_EQ(s.applied_cmd_seq, 1u);
  EXPECT_EQ(s.command_age_steps, 0);
  EXPECT_FLOAT_EQ(static_cast<float>(loop->simulator().applied().tau_right), 0.6f);

  // Nothing new for three steps: held, ageing by one per step; a duplicate
  // of frame 0's command arriving now is stale.
  ASSERT_TRUE(loop->commands_in().Push(CommandFor(0, 0.3f)));
  for (int i = 1; i <= 3; ++i) {
    ASSERT_TRUE(loop->Step(nullptr));
    ASSERT_TRUE(loop->states_out().Pop(&s));
    EXPECT_EQ(s.command_age_steps, i);
    EXPECT_FLOAT_EQ(static_cast<float>(loop->simulator().applied().tau_right), 0.6f);
  }
  // A command from another run, and one for a frame not yet sent, are ignored.
  CommandPod foreign = CommandFor(5, 0.9f);
  foreign.run_id = 7;
  ASSERT_TRUE(loop->commands_in().Push(foreign));
  ASSERT_TRUE(loop->commands_in().Push(CommandFor(99, 0.9f)));
  ASSERT_TRUE(loop->Step(nullptr));
  ASSERT_TRUE(loop->states_out().Pop(&s));
  EXPECT_EQ(s.applied_cmd_seq, 1u);
  const LoopStatsPod st = loop->Snapshot();
  EXPECT_EQ(st.no_command_steps, 1u);
  EXPECT_EQ(st.command_age_hist[0], 1u);
  EXPECT_EQ(st.command_age_hist[1], 1u);
  EXPECT_EQ(st.command_age_hist[4], 1u);
  EXPECT_EQ(st.commands_received, 6u);
  EXPECT_EQ(st.commands_stale, 1u);
  EXPECT_EQ(st.loop_delay.count, 1u);
}

// With the timer's deadlines: a command received 1.3 ms into period k takes
// effect there, and the loop delay the plant felt is 1.3 ms since frame k's
// deadline; one received after the next deadline waits for that period.
TEST(RtLoop, HitlCommandsTakeEffectAtTheirReceptionInstant) {
  auto loop = std::make_unique<RtLoop>(MakeConfig(Mode::kHitl));
  const std::int64_t p = 5'000'000, base = 1'000'000'000;
  rt::PeriodicTimer::Tick tick{base, base + 20'000, 20'000, 0};
  ASSERT_TRUE(loop->Step(&tick));  // frame 0 at D_0 = base
  CommandPod c = CommandFor(0, 0.5f);
  c.receive_mono_ns = base + 1'300'000;
  ASSERT_TRUE(loop->commands_in().Push(c));
  tick = {base + p, base + p + 20'000, 20'000, 0};
  const Simulator ref_before = loop->simulator();
  ASSERT_TRUE(loop->Step(&tick));  // integrates period 0: motors off, then 0.5 from 1.3 ms
  const LoopStatsPod st = loop->Snapshot();
  EXPECT_EQ(st.loop_delay.count, 1u);
  EXPECT_NEAR(double(st.loop_delay.max_ns), 1.3e6, 1.0);
  EXPECT_EQ(st.command_wait.max_ns, 0);  // in effect the instant it was received

  // The same period integrated by hand, in the two pieces.
  Simulator by_hand = ref_before;
  const InputPiece pieces[2] = {{0.0, PlantInput{}}, {1'300'000 * 1e-9, PlantInput{0.0, 0.0, 0.5, 0.5}}};
  by_hand.ApplyPieces(pieces, 2);
  EXPECT_EQ(loop->simulator().state(), by_hand.state());

  // Frame 1's command, received 0.2 ms after D_2 (during the wake-up): it
  // belongs to period 2, not 1.
  c = CommandFor(1, 0.7f);
  c.receive_mono_ns = base + 2 * p + 200'000;
  ASSERT_TRUE(loop->commands_in().Push(c));
  tick = {base + 2 * p, base + 2 * p + 300'000, 300'000, 0};
  ASSERT_TRUE(loop->Step(&tick));  // period 1: still 0.5 throughout
  EXPECT_FLOAT_EQ(static_cast<float>(loop->simulator().applied().tau_right), 0.5f);
  tick = {base + 3 * p, base + 3 * p + 20'000, 20'000, 0};
  ASSERT_TRUE(loop->Step(&tick));  // period 2: 0.7 from 0.2 ms
  EXPECT_FLOAT_EQ(static_cast<float>(loop->simulator().applied().tau_right), 0.7f);
  const LoopStatsPod st2 = loop->Snapshot();
  EXPECT_EQ(st2.loop_delay.count, 2u);
  EXPECT_NEAR(double(st2.loop_delay.max_ns), 5.2e6, 5.2e6 / 128);  // histogram resolution
}

// next_frame: the same command takes effect at the next frame instead.
TEST(RtLoop, HitlNextFrameHoldsACommandToTheNextFrame) {
  RtLoop::Config cfg = MakeConfig(Mode::kHitl);
  cfg.apply = ApplyMode::kNextFrame;
  auto loop = std::make_unique<RtLoop>(cfg);
  const std::int64_t p = 5'000'000, base = 1'000'000'000;
  rt::PeriodicTimer::Tick tick{base, base + 20'000, 20'000, 0};
  ASSERT_TRUE(loop->Step(&tick));
  CommandPod c = CommandFor(0, 0.5f);
  c.receive_mono_ns = base + 1'300'000;
  ASSERT_TRUE(loop->commands_in().Push(c));
  tick = {base + p, base + p + 20'000, 20'000, 0};
  ASSERT_TRUE(loop->Step(&tick));
  EXPECT_EQ(loop->simulator().applied().tau_right, 0.0);  // period 0 without it
  tick = {base + 2 * p, base + 2 * p + 20'000, 20'000, 0};
  ASSERT_TRUE(loop->Step(&tick));
  EXPECT_FLOAT_EQ(static_cast<float>(loop->simulator().applied().tau_right), 0.5f);
  const LoopStatsPod st = loop->Snapshot();
  EXPECT_EQ(st.apply_mode, static_cast<std::uint8_t>(ApplyMode::kNextFrame));
  EXPECT_NEAR(double(st.loop_delay.max_ns), 5e6, 5e6 / 128);
  EXPECT_NEAR(double(st.command_wait.max_ns), 3.7e6, 3.7e6 / 128);
}

// HITL takes one step more than the periods it integrates: the last only
// integrates, and sends no frame.
TEST(RtLoop, HitlEndsAfterIntegratingTheLastFramesPeriod) {
  RtLoop::Config cfg = MakeConfig(Mode::kHitl);
  cfg.max_steps = 10;
  auto loop = std::make_unique<RtLoop>(cfg);
  int calls = 0;
  while (loop->Step(nullptr)) ++calls;
  ++calls;
  EXPECT_EQ(calls, 11);
  EXPECT_EQ(loop->steps(), 10);
  FramePod f;
  StatePod s;
  int frames = 0, states = 0;
  while (loop->frames_out().Pop(&f)) ++frames;
  while (loop->states_out().Pop(&s)) ++states;
  EXPECT_EQ(frames, 10);
  EXPECT_EQ(states, 10);
  EXPECT_FALSE(loop->Step(nullptr));
}

TEST(RtLoop, LockstepCountsATimeoutWhenTheCommandNeverComes) {
  auto loop = std::make_unique<RtLoop>(MakeConfig(Mode::kLockstep));
  ASSERT_TRUE(loop->commands_in().Push(CommandFor(0, 0.5f)));
  ASSERT_TRUE(loop->Step(nullptr));  // answered
  ASSERT_TRUE(loop->Step(nullptr));  // frame 1 unanswered: waits 2 ms, holds command 0
  const LoopStatsPod st = loop->Snapshot();
  EXPECT_EQ(st.command_timeouts, 1u);
  EXPECT_EQ(st.command_age_hist[0], 1u);
  EXPECT_EQ(st.command_age_hist[1], 1u);
}

TEST(RtLoop, StopsAtTheEndOfTheManeuverAndCountsEveryFrame) {
  RtLoop::Config c = MakeConfig(Mode::kSil);
  c.max_steps = 1000;
  auto loop = std::make_unique<RtLoop>(c);
  int frames = 0;
  FramePod f;
  std::uint64_t expect = 0;
  while (loop->Step(nullptr)) {
    while (loop->frames_out().Pop(&f)) {
      EXPECT_EQ(f.seq, expect++);
      ++frames;
    }
  }
  while (loop->frames_out().Pop(&f)) ++frames;
  EXPECT_EQ(frames, 1000);
  EXPECT_FALSE(loop->Step(nullptr));
  EXPECT_EQ(loop->Snapshot().frames_dropped, 0u);
}

// Soak: the maneuver repeats (the reference of step k + one repetition is
// that of step k), the loop runs past one maneuver, every summary window is
// closed on time with that window's distributions, and none of it allocates.
TEST(RtLoop, SoakRepeatsTheManeuverAndClosesSummaryWindowsWithoutAllocating) {
  RtLoop::Config c = MakeConfig(Mode::kSil);
  c.sim.repeat_maneuver = true;
  c.summary_period_steps = 1000;
  const std::int64_t rep = 17000;  // 85 s at 200 Hz
  c.max_steps = rep + 2000;
  auto loop = std::make_unique<RtLoop>(c);
  ASSERT_EQ(loop->error(), nullptr);
  ASSERT_EQ(loop->simulator().repetition_steps(), rep);
  EXPECT_EQ(loop->total_steps(), rep + 2000);
  rt::PeriodicTimer::Tick tick{0, 0, 0, 0};
  std::vector<std::array<float, 4>> q_ref(static_cast<size_t>(rep + 2000));
  std::vector<LoopStatsPod> summaries;
  summaries.reserve(64);
  std::uint64_t allocations = 0, frames = 0;
  for (std::int64_t k = 0; k < rep + 2000; ++k) {
    tick.latency_ns = 1000 + k % 7;
    {
      test_support::AllocationCounter counter;
      const bool more = loop->Step(&tick);
      allocations += counter.allocations();
      ASSERT_EQ(more, k + 1 < rep + 2000);
    }
    FramePod f;
    while (loop->frames_out().Pop(&f)) {
      q_ref[f.seq] = f.q_ref;
      ++frames;
    }
    StatePod st;
    while (loop->states_out().Pop(&st)) {
    }
    LoopStatsPod p;
    while (loop->stats_out().Pop(&p)) {
      if (p.summary) summaries.push_back(p);
    }
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(frames, static_cast<std::uint64_t>(rep + 2000));
  // The reference repeats, and it does move (the first pitch stage is at 15 s).
  for (std::int64_t k = 0; k < 2000; ++k) EXPECT_EQ(q_ref[k], q_ref[k + rep]) << k;
  EXPECT_NE(q_ref[15 * 200 + 10], q_ref[0]);
  ASSERT_EQ(summaries.size(), 19u);
  for (size_t i = 0; i < summaries.size(); ++i) {
    EXPECT_EQ(summaries[i].steps, 1000u * (i + 1));
    EXPECT_EQ(summaries[i].wakeup_summary_window.count, 1000u) << i;
    // A step's compute time is known only once it ends, after it closed
    // the window: the closing step counts in the next window.
    EXPECT_EQ(summaries[i].compute_summary_window.count, i == 0 ? 999u : 1000u) << i;
    EXPECT_EQ(summaries[i].wakeup_summary_window.min_ns, 1000);
    EXPECT_EQ(summaries[i].wakeup_summary_window.max_ns, 1006);
    EXPECT_FALSE(summaries[i].final_window);
  }
  EXPECT_EQ(summaries.back().wakeup_total.count, static_cast<std::uint64_t>(rep + 2000));
  // After the last window: the next one is empty.
  const LoopStatsPod last = loop->CloseSummaryWindow();
  EXPECT_TRUE(last.summary);
  EXPECT_EQ(last.wakeup_summary_window.count, 0u);
}

}  // namespace
}  // namespace xvert::sim::node

namespace xvert::sim::node {
namespace {

// Lockstep, every frame answered; `poison` also sends, before each real
// answer, a command of this run for the same frame that must be refused.
std::vector<StatePod> FlyLockstep(int steps, bool poison, LoopStatsPod* stats) {
  auto loop = std::make_unique<RtLoop>(MakeConfig(Mode::kLockstep));
  std::vector<StatePod> truth;
  for (int k = 0; k < steps; ++k) {
    if (poison) {
      CommandPod nan = CommandFor(static_cast<std::uint64_t>(k), std::nanf(""));
      CommandPod roll = CommandFor(static_cast<std::uint64_t>(k), 0.5f);
      roll.delta_right_rad = 3.0f;
      CommandPod foreign = CommandFor(static_cast<std::uint64_t>(k), 0.9f);
      foreign.from_expected_writer = false;
      CommandPod sil = CommandFor(static_cast<std::uint64_t>(k), 0.9f);
      sil.source = CommandSource::kSil;
      CommandPod other_run = CommandFor(static_cast<std::uint64_t>(k), 0.9f);
      other_run.run_id = 43;
      for (const CommandPod& c : {nan, roll, foreign, sil, other_run}) EXPECT_TRUE(loop->commands_in().Push(c));
    }
    EXPECT_TRUE(loop->commands_in().Push(CommandFor(static_cast<std::uint64_t>(k), 0.5f)));
    loop->Step(nullptr);
    StatePod s;
    while (loop->states_out().Pop(&s)) truth.push_back(s);
    FramePod f;
    while (loop->frames_out().Pop(&f)) {
    }
    LoopStatsPod st;
    while (loop->stats_out().Pop(&st)) {
    }
  }
  *stats = loop->Snapshot();
  return truth;
}

TEST(RtLoopCommandCheck, RefusedCommandsChangeNothingInThePlantAndAreCountedByReason) {
  LoopStatsPod clean, poisoned;
  const std::vector<StatePod> a = FlyLockstep(400, false, &clean);
  const std::vector<StatePod> b = FlyLockstep(400, true, &poisoned);
  ASSERT_EQ(a.size(), 400u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].p_ned_m, b[i].p_ned_m) << "step " << i;
    ASSERT_EQ(a[i].q, b[i].q) << "step " << i;
    ASSERT_EQ(a[i].omega_rotor_radps, b[i].omega_rotor_radps) << "step " << i;
  }
  for (int r = 0; r < kCommandRejectReasons; ++r) EXPECT_EQ(clean.commands_rejected[static_cast<size_t>(r)], 0u);
  auto refused = [&](CommandReject r) { return poisoned.commands_rejected[static_cast<size_t>(r)]; };
  EXPECT_EQ(refused(CommandReject::kNonFinite), 400u);
  EXPECT_EQ(refused(CommandReject::kOutOfRange), 400u);
  EXPECT_EQ(refused(CommandReject::kForeignWriter), 400u);
  EXPECT_EQ(refused(CommandReject::kWrongSource), 400u);
  EXPECT_EQ(refused(CommandReject::kWrongRun), 400u);
  EXPECT_EQ(refused(CommandReject::kFutureFrame), 0u);
  EXPECT_EQ(poisoned.command_timeouts, 0u);
}

// Lockstep answered for the first 100 frames, then silent: the path goes
// stale after the configured periods and the failsafe acts.
struct Silence {
  LoopStatsPod stats;
  std::vector<StatePod> truth;
  int steps = 0;
};
Silence FlyIntoSilence(FailsafeAction action, int steps) {
  RtLoop::Config c = MakeConfig(Mode::kLockstep);
  c.failsafe = action;
  c.stale_after_periods = 3;
  c.lockstep_timeout_ns = 100'000;  // unanswered frames time out quickly
  auto loop = std::make_unique<RtLoop>(c);
  Silence out;
  for (int k = 0; k < steps; ++k) {
    if (k < 100) {
      EXPECT_TRUE(loop->commands_in().Push(CommandFor(static_cast<std::uint64_t>(k), 0.5f)));
    }
    const bool more = loop->Step(nullptr);
    ++out.steps;
    StatePod s;
    while (loop->states_out().Pop(&s)) out.truth.push_back(s);
    FramePod f;
    while (loop->frames_out().Pop(&f)) {
    }
    LoopStatsPod st;
    while (loop->stats_out().Pop(&st)) {
    }
    if (!more) break;
  }
  out.stats = loop->Snapshot();
  return out;
}

TEST(RtLoopFailsafe, AStalePathIsFoundAfterTheConfiguredPeriodsAndTimed) {
  const Silence hold = FlyIntoSilence(FailsafeAction::kHold, 150);
  EXPECT_EQ(hold.steps, 150);
  EXPECT_EQ(hold.stats.stale_events, 1u);
  // Periods 100, 101, 102 bring no new command: stale at the end of 102.
  EXPECT_DOUBLE_EQ(hold.stats.failsafe_first_s, 102 * 0.005);
  EXPECT_EQ(hold.stats.failsafe_periods, 150u - 102u);
  EXPECT_EQ(hold.stats.failsafe_longest_periods, 48u);
  EXPECT_TRUE(hold.stats.failsafe_engaged);
  EXPECT_EQ(hold.stats.failsafe_action, static_cast<std::uint8_t>(FailsafeAction::kHold));
}

TEST(RtLoopFailsafe, HoverAndMotorsOffReplaceTheStaleCommandFromTheNextPeriod) {
  const Silence hold = FlyIntoSilence(FailsafeAction::kHold, 160);
  const Silence hover = FlyIntoSilence(FailsafeAction::kHover, 160);
  const Silence off = FlyIntoSilence(FailsafeAction::kMotorsOff, 160);
  ASSERT_EQ(hold.truth.size(), 160u);
  ASSERT_EQ(hover.truth.size(), 160u);
  ASSERT_EQ(off.truth.size(), 160u);
  // Up to the period that found the path stale, the same flight.
  for (std::size_t i = 0; i <= 102; ++i) {
    ASSERT_EQ(hold.truth[i].omega_rotor_radps, hover.truth[i].omega_rotor_radps) << i;
    ASSERT_EQ(hold.truth[i].omega_rotor_radps, off.truth[i].omega_rotor_radps) << i;
  }
  // Then: held at tau 0.5, the hover trim (above 0.5 here) and zero.
  EXPECT_NE(hold.truth[103].omega_rotor_radps, hover.truth[103].omega_rotor_radps);
  EXPECT_LT(off.truth[159].omega_rotor_radps[0], 0.2 * hold.truth[159].omega_rotor_radps[0]);
  EXPECT_NE(hover.truth[159].omega_rotor_radps[0], hold.truth[159].omega_rotor_radps[0]);
  EXPECT_EQ(hover.stats.stale_events, 1u);
  EXPECT_EQ(off.stats.stale_events, 1u);
}

TEST(RtLoopFailsafe, StopEndsTheRunAtThePeriodThatFoundThePathStale) {
  const Silence stop = FlyIntoSilence(FailsafeAction::kStop, 1000);
  EXPECT_EQ(stop.steps, 103);
  EXPECT_EQ(stop.truth.size(), 103u);
  EXPECT_TRUE(stop.stats.stopped_by_failsafe);
  EXPECT_EQ(stop.stats.stale_events, 1u);
}

}  // namespace
}  // namespace xvert::sim::node
