// Tests of the metrics (rt_sim/src/metrics.cpp): MATLAB's medfilt1 with zero
// padding, and (62)-(63) as ARCHITECTURE.md, "Metrics", defines them.
//
// medfilt1(x, n): for odd n, y(k) = median(x(k-(n-1)/2 : k+(n-1)/2)); for even
// n, y(k) = median(x(k-n/2 : k+n/2-1)), the mean of the two middle values;
// x = 0 outside 1..N. The first two examples are MathWorks' own ("Median
// Filtering" in the Signal Processing Toolbox guide); the others are worked
// by hand below.
#include "xvert/sim/metrics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace xvert::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct MedCase {
  const char* name;
  std::vector<double> x;
  int n;
  std::vector<double> y;
};

class MedFilt1Test : public ::testing::TestWithParam<MedCase> {};

TEST_P(MedFilt1Test, MatchesMatlab) {
  const MedCase& c = GetParam();
  const std::vector<double> y = MedFilt1(c.x, c.n);
  ASSERT_EQ(y.size(), c.y.size());
  for (size_t k = 0; k < y.size(); ++k) EXPECT_DOUBLE_EQ(y[k], c.y[k]) << "k = " << k + 1;
}

INSTANTIATE_TEST_SUITE_P(
    Examples, MedFilt1Test,
    ::testing::Values(
        // MathWorks: medfilt1([4 3 5 2 8 9 1], 4) and (..., 3).
        MedCase{"MathWorksEven4", {4, 3, 5, 2, 8, 9, 1}, 4, {1.5, 3.5, 3.5, 4.0, 6.5, 5.0, 4.5}},
        MedCase{"MathWorksOdd3", {4, 3, 5, 2, 8, 9, 1}, 3, {3, 4, 3, 5, 8, 8, 1}},
        // Odd 3 by hand: y1 = med(0,1,5), y2 = med(1,5,2), ..., y5 = med(8,3,0).
        MedCase{"Odd3", {1, 5, 2, 8, 3}, 3, {1, 2, 5, 3, 3}},
        // n = 2: y(k) = (x(k-1) + x(k)) / 2, the window reaches one back.
        MedCase{"Even2", {2, 4, 6}, 2, {1, 3, 5}},
        // Ramp 1..12, n = 10: window x(k-5 .. k+4). k = 1: five zeros and 1..5,
        // median (0 + 1)/2; inside, y(k) = k - 1/2 (the even window lags half
        // a sample); from k = 9 the trailing zeros pin it at (7 + 8)/2.
        MedCase{"RampEven10",
                {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12},
                10,
                {0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 7.5, 7.5, 7.5, 7.5}},
        // Ones with a spike of 10 at k = 6, n = 10: the spike never shows; k = 1
        // has five padded zeros (median 0.5), the end at most four (median 1).
        MedCase{"SpikeEven10",
                {1, 1, 1, 1, 1, 10, 1, 1, 1, 1, 1, 1, 1, 1, 1},
                10,
                {0.5, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1}},
        // Window longer than the signal: n = 10 on three samples. k = 1:
        // x(-4..5) = 0 0 0 0 0 3 -1 2 0 0 -> sorted -1 0 0 0 0 0 0 0 2 3, median 0.
        MedCase{"ShortEven10", {3, -1, 2}, 10, {0, 0, 0}},
        MedCase{"Identity1", {3, -1, 2}, 1, {3, -1, 2}}),
    [](const auto& tp) { return std::string(tp.param.name); });

// The sliding sorted window gives, sample for sample, the median of the
// window sorted afresh (MATLAB's definition, zero-padded), with ties, zeros
// and windows longer than the signal.
TEST(MedFilt1, SlidingWindowIsTheFullSortAtEverySample) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> small(-3, 3);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int n : {1, 2, 3, 4, 9, 10, 11, 25}) {
    for (int len : {1, 5, 10, 17, 300}) {
      std::vector<double> x(static_cast<size_t>(len));
      for (size_t i = 0; i < x.size(); ++i) x[i] = (i % 3 == 0) ? small(rng) : gauss(rng);
      const std::vector<double> y = MedFilt1(x, n);
      const long before = n % 2 == 1 ? (n - 1) / 2 : n / 2;
      for (long k = 0; k < len; ++k) {
        std::vector<double> w;
        for (long j = 0; j < n; ++j) {
          const long i = k - before + j;
          w.push_back(i >= 0 && i < len ? x[static_cast<size_t>(i)] : 0.0);
        }
        std::sort(w.begin(), w.end());
        const size_t h = static_cast<size_t>(n / 2);
        const double want = n % 2 == 1 ? w[h] : 0.5 * (w[h - 1] + w[h]);
        ASSERT_EQ(y[static_cast<size_t>(k)], want) << "n " << n << " len " << len << " k " << k;
      }
    }
  }
}

TEST(MedFilt1, RejectsAWindowBelowOne) {
  EXPECT_THROW(MedFilt1({1, 2, 3}, 0), std::invalid_argument);
  EXPECT_TRUE(MedFilt1({}, 10).empty());
}

// ---------------------------------------------------------------------------
// ComputeMetrics (62)-(63) on synthetic signals.

struct Signals {
  std::vector<double> t;
  std::vector<std::array<double, 4>> q, q_ref;
  std::vector<std::array<double, 3>> u;
};

// 0 <= t <= 10 s at 200 Hz (2001 samples).
Signals Make(double a1, double c2, double alt, double slope, double dc) {
  Signals s;
  const int n = 2001;
  for (int k = 0; k < n; ++k) {
    const double t = 0.005 * k;
    s.t.push_back(t);
    s.q_ref.push_back({M_SQRT1_2, 0.0, M_SQRT1_2, 0.0});
    // Errors: q1 a sine of amplitude a1 at 1 Hz, q2 a constant c2, q3 none;
    // and a w error that the metric must ignore.
    s.q.push_back({M_SQRT1_2 + 0.3, -a1 * std::sin(2 * kPi * t), M_SQRT1_2 - c2, 0.0});
    // Inputs: da alternates +-alt about dc, de is a ramp, tr is constant.
    s.u.push_back({dc + (k % 2 == 0 ? alt : -alt), slope * k, dc});
  }
  return s;
}

TEST(ComputeMetrics, RmsOfKnownErrors) {
  const Signals s = Make(0.02, 0.015, 0.0, 0.0, 0.0);
  const TrackingMetrics m = ComputeMetrics(s.t, s.q, s.q_ref, s.u, 2.0, 8.0);
  // 2 <= t <= 8 inclusive: 1201 samples, six whole periods of the sine plus
  // one sample (at t = 2 and t = 8 the sine is 0).
  EXPECT_EQ(m.samples, 1201);
  EXPECT_NEAR(m.rms_q[0], 0.02 / std::sqrt(2.0) * std::sqrt(1200.0 / 1201.0), 1e-12);
  EXPECT_NEAR(m.rms_q[1], 0.015, 1e-12);
  EXPECT_NEAR(m.rms_q[2], 0.0, 1e-15);
  EXPECT_NEAR(m.rms_q_mean, (m.rms_q[0] + m.rms_q[1] + m.rms_q[2]) / 3.0, 1e-15);
}

TEST(ComputeMetrics, MuOfKnownInputs) {
  // da: +-0.01 about 0.3, so away from the ends medfilt10 gives the mean of
  // the two middle values, 0.3, and u - medfilt = +-0.01: mu = 0.01.
  // de: a ramp of 1e-4 per sample; the even window lags half a sample, so
  // u - medfilt = 0.5e-4 everywhere inside: mu = 5e-5.
  // tr: constant: mu = 0 (inside; the zero padding only touches the ends).
  const Signals s = Make(0.0, 0.0, 0.01, 1e-4, 0.3);
  const TrackingMetrics m = ComputeMetrics(s.t, s.q, s.q_ref, s.u, 2.0, 8.0);
  EXPECT_NEAR(m.mu[0], 0.01, 1e-12);
  EXPECT_NEAR(m.mu[1], 0.5e-4, 1e-12);
  EXPECT_NEAR(m.mu[2], 0.0, 1e-15);
  EXPECT_NEAR(m.mu_mean, (0.01 + 0.5e-4) / 3.0, 1e-12);
  EXPECT_NEAR(m.rms_q_mean, 0.0, 1e-15);
  // The default window is 10; with 3 the ramp has no lag (odd, centred).
  EXPECT_NEAR(ComputeMetrics(s.t, s.q, s.q_ref, s.u, 2.0, 8.0, 3).mu[1], 0.0, 1e-12);
}

TEST(ComputeMetrics, MedianRunsOverTheWholeRecordBeforeTheWindowIsTaken) {
  // With the window starting at the first sample, the zero padding of the
  // record's start shows: at k = 0, medfilt10 of a constant 0.3 is 0.15.
  const Signals s = Make(0.0, 0.0, 0.0, 0.0, 0.3);
  const TrackingMetrics m = ComputeMetrics(s.t, s.q, s.q_ref, s.u, 0.0, 10.0);
  EXPECT_EQ(m.samples, 2001);
  EXPECT_NEAR(m.mu[2], std::sqrt(0.15 * 0.15 / 2001.0), 1e-12);
  // Starting one sample later it is gone.
  EXPECT_NEAR(ComputeMetrics(s.t, s.q, s.q_ref, s.u, 0.005, 10.0).mu[2], 0.0, 1e-15);
}

TEST(ComputeMetrics, EmptyWindowAndLengthMismatch) {
  const Signals s = Make(0.02, 0.0, 0.0, 0.0, 0.0);
  const TrackingMetrics m = ComputeMetrics(s.t, s.q, s.q_ref, s.u, 20.0, 30.0);
  EXPECT_EQ(m.samples, 0);
  EXPECT_EQ(m.rms_q_mean, 0.0);
  Signals bad = s;
  bad.u.pop_back();
  EXPECT_THROW(ComputeMetrics(bad.t, bad.q, bad.q_ref, bad.u, 2.0, 8.0), std::invalid_argument);
}

}  // namespace
}  // namespace xvert::sim
