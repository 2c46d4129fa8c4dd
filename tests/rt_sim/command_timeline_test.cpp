// Commands taking effect at their arrival instant (command_timeline.hpp,
// Simulator::ApplyPieces): a command arriving mid-step changes the state
// exactly as integrating the two pieces separately; several arrivals in one
// step are ordered; an old command arriving after a newer one is ignored;
// an arrival on a step boundary takes effect at that boundary; next_frame
// holds every arrival to the next frame; and the batch replay is smooth in
// the delay where it used to jump by whole steps.
#include <gtest/gtest.h>

#include <cmath>

#include "xvert/sim/closed_loop.hpp"
#include "xvert/sim/command_timeline.hpp"
#include "xvert/sim/experiment.hpp"
#include "xvert/sim/integrator.hpp"
#include "xvert/sim/simulator.hpp"
#include "xvert/sim/trim.hpp"

namespace xvert::sim {
namespace {

using Timeline = CommandTimeline<int, 16>;
constexpr double kDt = 0.005;

TEST(CommandTimeline, NothingArrivedMeansOnePieceWithoutACommand) {
  Timeline t;
  Timeline::Segment s[Timeline::kMaxSegments];
  ASSERT_EQ(t.Period(0.0, kDt, s), 1u);
  EXPECT_FALSE(s[0].has_command);
  EXPECT_EQ(s[0].begin_s, 0.0);
  EXPECT_FALSE(t.has_command());
}

TEST(CommandTimeline, ACommandArrivingMidStepSplitsThePeriod) {
  Timeline t;
  Timeline::Segment s[Timeline::kMaxSegments];
  ASSERT_TRUE(t.Add(0, 0.0, 0.0, 10));  // at the start: one piece
  ASSERT_EQ(t.Period(0.0, kDt, s), 1u);
  EXPECT_EQ(s[0].payload, 10);
  EXPECT_TRUE(s[0].fresh);
  EXPECT_DOUBLE_EQ(s[0].delay_s, 0.0);
  ASSERT_TRUE(t.Add(1, kDt, kDt + 0.0013, 11));
  ASSERT_EQ(t.Period(kDt, kDt, s), 2u);
  EXPECT_EQ(s[0].payload, 10);
  EXPECT_FALSE(s[0].fresh);
  EXPECT_NEAR(s[1].begin_s, 0.0013, 1e-15);
  EXPECT_EQ(s[1].payload, 11);
  EXPECT_TRUE(s[1].fresh);
  EXPECT_NEAR(s[1].delay_s, 0.0013, 1e-15);
  EXPECT_EQ(t.seq(), 1);
  EXPECT_EQ(t.current(), 11);
}

TEST(CommandTimeline, SeveralArrivalsInOneStepAreOrderedByTime) {
  Timeline t;
  Timeline::Segment s[Timeline::kMaxSegments];
  // Added out of order; command 2 overtakes command 1 (it arrives earlier).
  ASSERT_TRUE(t.Add(3, 0.0, 0.004, 30));
  ASSERT_TRUE(t.Add(1, 0.0, 0.001, 10));
  ASSERT_TRUE(t.Add(2, 0.0, 0.002, 20));
  ASSERT_EQ(t.Period(0.0, kDt, s), 4u);
  EXPECT_FALSE(s[0].has_command);
  EXPECT_EQ(s[1].payload, 10);
  EXPECT_EQ(s[2].payload, 20);
  EXPECT_EQ(s[3].payload, 30);
  EXPECT_NEAR(s[1].begin_s, 0.001, 1e-15);
  EXPECT_NEAR(s[2].begin_s, 0.002, 1e-15);
  EXPECT_NEAR(s[3].begin_s, 0.004, 1e-15);
  EXPECT_EQ(t.stale(), 0u);
}

TEST(CommandTimeline, AnOlderCommandArrivingAfterANewerOneIsIgnored) {
  Timeline t;
  Timeline::Segment s[Timeline::kMaxSegments];
  ASSERT_TRUE(t.Add(5, 0.025, 0.0251, 50));
  ASSERT_TRUE(t.Add(4, 0.020, 0.0262, 40));  // reordered on the way: later, older
  ASSERT_EQ(t.Period(0.025, kDt, s), 2u);
  EXPECT_EQ(s[1].payload, 50);
  EXPECT_EQ(t.current(), 50);
  EXPECT_EQ(t.stale(), 1u);
  // Also across periods: an old one arriving in a later period.
  ASSERT_TRUE(t.Add(3, 0.015, 0.0301, 30));
  ASSERT_EQ(t.Period(0.030, kDt, s), 1u);
  EXPECT_EQ(s[0].payload, 50);
  EXPECT_FALSE(s[0].fresh);
  EXPECT_EQ(t.stale(), 2u);
}

// Not stale: neither arrived after the other took effect.
TEST(CommandTimeline, TwoCommandsAtTheSameInstantTheNewerWins) {
  Timeline t;
  Timeline::Segment s[Timeline::kMaxSegments];
  ASSERT_TRUE(t.Add(2, 0.0, 0.002, 20));
  ASSERT_TRUE(t.Add(1, 0.0, 0.002, 10));
  ASSERT_EQ(t.Period(0.0, kDt, s), 2u);
  EXPECT_EQ(s[1].payload, 20);
  EXPECT_EQ(s[1].seq, 2);
  EXPECT_EQ(t.stale(), 0u);
}

TEST(CommandTimeline, AnArrivalOnAStepBoundaryTakesEffectAtThatBoundary) {
  Timeline t;
  Timeline::Segment s[Timeline::kMaxSegments];
  // Exactly one period late, with the rounding of k * dt: in the next
  // period, from its start, not as a sliver at the end of this one.
  const double t3 = 3 * kDt, t4 = 4 * kDt;
  ASSERT_TRUE(t.Add(3, t3, t3 + kDt, 30));
  ASSERT_EQ(t.Period(t3, kDt, s), 1u);
  EXPECT_FALSE(s[0].has_command);
  EXPECT_EQ(t.in_flight(), 1u);
  ASSERT_EQ(t.Period(t4, kDt, s), 1u);
  EXPECT_EQ(s[0].payload, 30);
  EXPECT_TRUE(s[0].fresh);
  EXPECT_NEAR(s[0].delay_s, kDt, 1e-12);
  // Within 1 ns of the boundary is the boundary.
  ASSERT_TRUE(t.Add(4, t4, t4 + kDt - 0.5e-9, 40));
  ASSERT_EQ(t.Period(t4, kDt, s), 1u);
  EXPECT_EQ(s[0].payload, 30);
  ASSERT_EQ(t.Period(5 * kDt, kDt, s), 1u);
  EXPECT_EQ(s[0].payload, 40);
}

TEST(CommandTimeline, NextFrameHoldsEveryArrivalToTheNextFrame) {
  Timeline t(ApplyMode::kNextFrame);
  Timeline::Segment s[Timeline::kMaxSegments];
  ASSERT_TRUE(t.Add(0, 0.0, 0.0001, 10));
  ASSERT_TRUE(t.Add(1, 0.0, 0.0049, 11));
  ASSERT_EQ(t.Period(0.0, kDt, s), 1u);
  EXPECT_FALSE(s[0].has_command);
  ASSERT_EQ(t.Period(kDt, kDt, s), 1u);
  EXPECT_EQ(s[0].payload, 11);  // both due at t_1: the newer
  EXPECT_NEAR(s[0].delay_s, kDt, 1e-15);
}

TEST(CommandTimeline, AFullTimelineRefusesAndCounts) {
  CommandTimeline<int, 2> t;
  EXPECT_TRUE(t.Add(0, 0.0, 1.0, 0));
  EXPECT_TRUE(t.Add(1, 0.0, 1.0, 1));
  EXPECT_FALSE(t.Add(2, 0.0, 1.0, 2));
  EXPECT_EQ(t.full(), 1u);
}

TEST(CommandTimeline, ParsesTheModeNames) {
  ApplyMode m = ApplyMode::kNextFrame;
  EXPECT_TRUE(ParseApplyMode("arrival", &m));
  EXPECT_EQ(m, ApplyMode::kArrival);
  EXPECT_TRUE(ParseApplyMode("next_frame", &m));
  EXPECT_EQ(m, ApplyMode::kNextFrame);
  EXPECT_FALSE(ParseApplyMode("late", &m));
  EXPECT_STREQ(ToString(ApplyMode::kArrival), "arrival");
}

// --- The plant over the pieces ---------------------------------------------

SimulatorSetup PlantSetup() {
  const LoadedExperiment e = LoadExperiment(DefaultExperimentConfig(XVERT_SOURCE_DIR));
  return {e.vehicle, e.sensors, e.maneuver, 0.005, 1, false, 0.0025};
}

TEST(ApplyPieces, OnePieceIsExactlyApply) {
  const SimulatorSetup s = PlantSetup();
  Simulator a(s), b(s);
  const PlantInput u{0.1, -0.1, 0.4, 0.45};
  const InputPiece p{0.0, u};
  for (int k = 0; k < 50; ++k) {
    a.Apply(u);
    b.ApplyPieces(&p, 1);
  }
  EXPECT_EQ(a.state(), b.state());  // bit for bit
}

TEST(ApplyPieces, ACommandMidStepIsTheTwoPiecesIntegratedSeparately) {
  const SimulatorSetup s = PlantSetup();
  Simulator sim(s);
  const PlantInput u0{0.0, 0.0, 0.42, 0.42}, u1{0.2, -0.2, 0.5, 0.4};
  const InputPiece p[2] = {{0.0, u0}, {0.0013, u1}};
  const StateVector x0 = sim.state();
  sim.ApplyPieces(p, 2);
  // By hand: 0.0013 s with u0 (one RK4 step, under the 2.5 ms bound), then
  // 0.0037 s with u1 (two steps of 1.85 ms).
  VehicleModel model(s.vehicle);
  StateVector x = Rk4Step(model, x0, u0, 0.0013, 1);
  x = Rk4Step(model, x, u1, 0.005 - 0.0013, 2);
  EXPECT_EQ(sim.state(), x);
  EXPECT_EQ(sim.step(), 1);
  EXPECT_EQ(sim.applied().tau_right, u1.tau_right);  // the next Sense() sees the input at t_1
  // And it differs from holding either input over the whole period.
  Simulator held0(s), held1(s);
  held0.Apply(u0);
  held1.Apply(u1);
  EXPECT_NE(sim.state(), held0.state());
  EXPECT_NE(sim.state(), held1.state());
}

// Sense() evaluates the derivative at x_k with the held input; a period that
// begins with that input (the held piece before a command's arrival) takes it
// as its first RK4 stage. The result is the integration from scratch, bit for
// bit, whether or not the first piece's input is the held one.
TEST(ApplyPieces, TheSensedDerivativeAsFirstStageChangesNoBit) {
  const SimulatorSetup s = PlantSetup();
  Simulator sim(s);
  VehicleModel model(s.vehicle);
  const PlantInput u[3] = {{0.0, 0.0, 0.42, 0.42}, {0.2, -0.2, 0.5, 0.4}, {-0.1, 0.15, 0.45, 0.47}};
  for (int k = 0; k < 60; ++k) {
    (void)sim.Sense();
    const StateVector x0 = sim.state();
    const PlantInput held = sim.applied();
    const PlantInput next = u[k % 3];
    StateVector x;
    if (k % 4 == 3) {  // a whole period with a new input: nothing to reuse
      sim.Apply(next);
      x = Rk4Step(model, x0, next, 0.005, 2);
    } else if (k % 4 == 2) {  // a whole period with the held input: reused
      sim.Apply(held);
      x = Rk4Step(model, x0, held, 0.005, 2);
    } else {  // held until an arrival inside the period, then the new one
      const double at = k % 4 == 0 ? 0.0013 : 0.0031;
      const InputPiece p[2] = {{0.0, held}, {at, next}};
      sim.ApplyPieces(p, 2);
      x = Rk4Step(model, x0, held, at, at < 0.0025 ? 1 : 2);   // sub-steps of at most 2.5 ms
      x = Rk4Step(model, x, next, 0.005 - at, at < 0.0025 ? 2 : 1);
    }
    ASSERT_EQ(sim.state(), x) << "period " << k;
  }
}

// --- The batch replay -------------------------------------------------------

double MeanRmsQ(ctrl::ControllerKind k, double delay_ms, ApplyMode mode) {
  const LoadedExperiment e = LoadExperiment(
      {std::string(XVERT_SOURCE_DIR) + "/config/xvert.yaml", std::string(XVERT_SOURCE_DIR) + "/config/gains/hitl.yaml",
       std::string(XVERT_SOURCE_DIR) + "/config/maneuver_benchmark.yaml"});
  SilSetup s = MakeSilSetup(e, k, 1);
  s.record = false;
  s.apply = mode;
  s.delay = DelayModel::Constant(delay_ms * 1e-3);
  return RunSil(s).metrics.rms_q_mean;
}

// Under next_frame a delay is felt in whole periods: 0.5 and 4.9 ms are the
// same flight, 5.1 ms jumps to two periods. Under arrival they differ, and
// 5.0 -> 5.1 ms is a small change, far smaller than 0.5 -> 5.0 ms.
TEST(DelayReplay, ArrivalIsContinuousInTheDelayWhereNextFrameJumps) {
  const ctrl::ControllerKind k = ctrl::ControllerKind::kNdi;
  EXPECT_EQ(MeanRmsQ(k, 0.5, ApplyMode::kNextFrame), MeanRmsQ(k, 4.9, ApplyMode::kNextFrame));
  const double nf50 = MeanRmsQ(k, 5.0, ApplyMode::kNextFrame), nf51 = MeanRmsQ(k, 5.1, ApplyMode::kNextFrame);
  const double a05 = MeanRmsQ(k, 0.5, ApplyMode::kArrival), a49 = MeanRmsQ(k, 4.9, ApplyMode::kArrival);
  const double a50 = MeanRmsQ(k, 5.0, ApplyMode::kArrival), a51 = MeanRmsQ(k, 5.1, ApplyMode::kArrival);
  EXPECT_NE(a05, a49);
  // A whole period late is a whole period late in either mode.
  EXPECT_EQ(a50, nf50);
  EXPECT_GT(std::fabs(nf51 - nf50), 5.0 * std::fabs(a51 - a50));
  EXPECT_LT(std::fabs(a51 - a50), std::fabs(a50 - a05));
}

// The FC's compute time is part of the path: 1 ms of compute and 1.5 ms of
// link fly as 2.5 ms of link (the sums differ in the last bit, which the
// 85 s flight amplifies to about 1e-9 of the metrics), and not as 1.5 ms.
TEST(DelayReplay, FcComputeTimeAddsToTheLinkDelay) {
  const LoadedExperiment e = LoadExperiment(DefaultExperimentConfig(XVERT_SOURCE_DIR));
  SilSetup a = MakeSilSetup(e, ctrl::ControllerKind::kIndi, 3), b = a, c = a;
  a.record = b.record = c.record = false;
  a.delay = DelayModel::Constant(0.0015);
  a.fc_compute = DelayModel::Constant(0.001);
  b.delay = DelayModel::Constant(0.0025);
  c.delay = DelayModel::Constant(0.0015);
  const SilResult ra = RunSil(a), rb = RunSil(b), rc = RunSil(c);
  EXPECT_NEAR(ra.metrics.rms_q_mean, rb.metrics.rms_q_mean, 1e-6 * rb.metrics.rms_q_mean);
  EXPECT_NEAR(ra.metrics.mu_mean, rb.metrics.mu_mean, 1e-6 * rb.metrics.mu_mean);
  EXPECT_GT(std::fabs(rc.metrics.mu_mean - rb.metrics.mu_mean), 1e-3 * rb.metrics.mu_mean);
}

}  // namespace
}  // namespace xvert::sim
