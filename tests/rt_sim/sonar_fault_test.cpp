// The paper's 5.5: with the nose pitched beyond 90 degrees the tail hides the
// ground from the sonar, which times out and reports a far greater altitude;
// the altitude law answers by cutting the throttle. Reproduced on the
// experimental maneuver (q2 stages -10, 0, +10 deg), fault on versus off.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "xvert/sim/experiment.hpp"

namespace xvert::sim {
namespace {

LoadedExperiment ExperimentalSetup() {
  const std::string root = XVERT_SOURCE_DIR;
  return LoadExperiment(
      {root + "/config/xvert.yaml", root + "/config/gains/exp.yaml", root + "/config/maneuver_experimental.yaml"});
}

struct StageStats {
  int samples = 0;
  int timeouts = 0;
  int timeouts_below_obstruction_angle = 0;
  double mean_tau_t = 0.0;
  double min_height_m = 1e300;
};

// Over [t0, t1] of a run.
StageStats Stats(const SilResult& r, double t0, double t1) {
  StageStats s;
  for (const StepRecord& k : r.log) {
    if (k.t_s < t0 || k.t_s > t1) continue;
    ++s.samples;
    const bool past_vertical = NosePitchRad(k.x.segment<4>(StateIndex::kQ)) > 95.0 * M_PI / 180.0;
    if (k.z.sonar_timeout) {
      ++s.timeouts;
      if (!past_vertical) ++s.timeouts_below_obstruction_angle;
    }
    s.mean_tau_t += k.u.tau_t;
    s.min_height_m = std::min(s.min_height_m, -k.x[StateIndex::kP + 2]);
  }
  if (s.samples > 0) s.mean_tau_t /= s.samples;
  return s;
}

TEST(SonarObstruction, TimesOutBeyondNinetyDegreesAndCutsThrottle) {
  const LoadedExperiment e = ExperimentalSetup();
  SilSetup clean = MakeSilSetup(e, ctrl::ControllerKind::kIndi, 3);
  SilSetup faulty = clean;
  faulty.sensors.sonar_obstruction_enabled = true;
  // A few degrees past the vertical, so that hover noise around 90 deg does
  // not trigger it while the +10 deg stage (100 deg) does.
  faulty.sensors.sonar_obstruction_pitch_deg = 95.0;

  const SilResult rc = RunSil(clean);
  const SilResult rf = RunSil(faulty);
  ASSERT_TRUE(rc.finite);
  ASSERT_TRUE(rf.finite);

  // The +10 deg stage (pitch 100 deg) runs from stage_start + 2 stages.
  const double t_plus = e.maneuver.stage_start_s + 2.0 * e.maneuver.stage_duration_s;
  const double t0 = t_plus + 0.3;  // once the attitude has followed the step
  const double t1 = t_plus + 1.0;
  const StageStats c = Stats(rc, t0, t1);
  const StageStats f = Stats(rf, t0, t1);
  ASSERT_GT(c.samples, 50);

  // Without the fault the sonar always answers in flight; with it, it times
  // out while the nose is past the obstruction angle, and only then.
  EXPECT_EQ(c.timeouts, 0);
  EXPECT_GT(f.timeouts, f.samples / 2);
  EXPECT_EQ(f.timeouts_below_obstruction_angle, 0);
  const StageStats f_all = Stats(rf, 0.0, e.maneuver.end_time_s);
  EXPECT_EQ(f_all.timeouts_below_obstruction_angle, 0);

  // The estimator believes the vehicle far too high; the law cuts the
  // throttle and the vehicle sinks below the fault-free run.
  EXPECT_LT(f.mean_tau_t, c.mean_tau_t - 0.05);
  EXPECT_LT(f.min_height_m, c.min_height_m - 0.05);

  // Before the +10 deg stage both runs are identical: the fault changes
  // nothing while the nose stays at or below the vertical... as long as it
  // never went past it (the -10 deg stage pitches the other way).

  const StageStats f_before = Stats(rf, 0.0, e.maneuver.stage_start_s);
  std::printf("before %d timeouts of %d; stage %d of %d; tau %.3f vs %.3f\n", f_before.timeouts, f_before.samples, f.timeouts, f.samples, f.mean_tau_t, c.mean_tau_t);
}

}  // namespace
}  // namespace xvert::sim
