// Tests of the bilinear (Tustin) discretisation (61) of the estimator and
// INDI filters (controllers/src/discrete_filter.cpp): LPF/HPF (35), the
// second-order derivative SD (58) and the command filter CF (59).
//
// The bilinear map s = (2/Ts)(1 - z^-1)/(1 + z^-1) takes z = e^{j w Ts} to
// s = j (2/Ts) tan(w Ts / 2), so the discrete response at w must equal the
// continuous one at the prewarped frequency (2/Ts) tan(w Ts / 2) exactly, and
// approach the continuous one at w itself when w Ts << 1.
#include "xvert/ctrl/discrete_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <string>

namespace xvert::ctrl {
namespace {

using cd = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;

cd Discrete(const DiscreteFilter& f, double w, double ts) {
  const cd zi = std::exp(cd(0.0, -w * ts));  // z^-1
  const float* n = f.num();
  const float* d = f.den();
  return (double(n[0]) + double(n[1]) * zi + double(n[2]) * zi * zi) /
         (1.0 + double(d[1]) * zi + double(d[2]) * zi * zi);
}

struct FilterCase {
  std::string name;
  double ts;
  std::function<DiscreteFilter()> make;
  std::function<cd(cd)> continuous;  // H(s)
  double dc_gain;
};

FilterCase Lpf(double tau, double ts) {
  return {"Lpf" + std::to_string(static_cast<int>(tau * 1000)) + "ms", ts,
          [=] { return DiscreteFilter::LowPass(static_cast<float>(tau), static_cast<float>(ts)); },
          [=](cd s) { return 1.0 / (tau * s + 1.0); }, 1.0};
}
FilterCase Hpf(double tau, double ts) {
  return {"Hpf" + std::to_string(static_cast<int>(tau * 1000)) + "ms", ts,
          [=] { return DiscreteFilter::HighPass(static_cast<float>(tau), static_cast<float>(ts)); },
          [=](cd s) { return tau * s / (tau * s + 1.0); }, 0.0};
}
FilterCase Sd(double w, double zeta, double ts) {
  return {"Sd" + std::to_string(static_cast<int>(w)) + "z" + std::to_string(static_cast<int>(zeta * 10)), ts,
          [=] {
            return DiscreteFilter::Derivative2(static_cast<float>(w), static_cast<float>(zeta), static_cast<float>(ts));
          },
          [=](cd s) { return w * w * s / (s * s + 2.0 * zeta * w * s + w * w); }, 0.0};
}
FilterCase Cf(double tau, double ts) {
  return {"Cf" + std::to_string(static_cast<int>(tau * 1000)) + "ms", ts,
          [=] { return DiscreteFilter::CommandFilter(static_cast<float>(tau), static_cast<float>(ts)); },
          [=](cd s) { return 1.0 / (tau * s + 1.0); }, 1.0};
}
FilterCase Biquad(double ts) {
  // A general second order: (s^2 + 3 s + 100) / (2 s^2 + 5 s + 400).
  return {"Biquad", ts,
          [=] { return DiscreteFilter::FromContinuous(1.0f, 3.0f, 100.0f, 2.0f, 5.0f, 400.0f, static_cast<float>(ts)); },
          [=](cd s) { return (s * s + 3.0 * s + 100.0) / (2.0 * s * s + 5.0 * s + 400.0); }, 0.25};
}

class BilinearTest : public ::testing::TestWithParam<FilterCase> {};

TEST_P(BilinearTest, EqualsTheContinuousResponseAtThePrewarpedFrequency) {
  const FilterCase& c = GetParam();
  const DiscreteFilter f = c.make();
  ASSERT_TRUE(f.Valid());
  const double nyquist = kPi / c.ts;
  for (double frac = 0.001; frac < 0.95; frac *= 1.3) {
    const double w = frac * nyquist;
    const cd hd = Discrete(f, w, c.ts);
    const cd hc = c.continuous(cd(0.0, 2.0 / c.ts * std::tan(w * c.ts / 2.0)));
    // float coefficients: ~1e-7 each, amplified near the poles.
    EXPECT_LT(std::abs(hd - hc), 2e-5 + 2e-4 * std::abs(hc)) << "w = " << w;
  }
}

TEST_P(BilinearTest, CloseToTheContinuousResponseBelowOneTwentiethOfTheSampleRate) {
  const FilterCase& c = GetParam();
  const DiscreteFilter f = c.make();
  const double fs = 1.0 / c.ts;
  for (double frac = 0.01; frac <= 1.0; frac += 0.07) {
    const double w = 2.0 * kPi * frac * fs / 20.0;
    const cd hd = Discrete(f, w, c.ts);
    const cd hc = c.continuous(cd(0.0, w));
    // At f = fs/20 the warping is tan(pi/20)/(pi/20) - 1 = 0.8 %; the
    // response moves by at most that (first order) or twice (second order).
    EXPECT_LT(std::abs(hd - hc), 0.03 * std::max(std::abs(hc), 0.05 * c.dc_gain + 1e-3)) << "f = " << w / (2 * kPi);
  }
}

TEST_P(BilinearTest, DcGainIsThatOfTheContinuousFilter) {
  const FilterCase& c = GetParam();
  const DiscreteFilter f = c.make();
  const float* n = f.num();
  const float* d = f.den();
  EXPECT_NEAR((n[0] + n[1] + n[2]) / (1.0f + d[1] + d[2]), c.dc_gain, 1e-5);
}

TEST_P(BilinearTest, ResetToGivesASteadyOutput) {
  const FilterCase& c = GetParam();
  DiscreteFilter f = c.make();
  const float x = 3.7f;
  f.ResetTo(x);
  for (int k = 0; k < 200; ++k) {
    ASSERT_NEAR(f.Update(x), c.dc_gain * x, 2e-5 * (1.0 + std::fabs(c.dc_gain * x))) << "k = " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Filters, BilinearTest,
                         ::testing::Values(Lpf(0.1, 0.005), Lpf(0.01, 0.005), Hpf(0.1, 0.005), Sd(50, 2.0, 0.005),
                                           Sd(100, 0.7, 0.005), Cf(0.01, 0.005), Cf(0.05, 0.005), Biquad(0.01)),
                         [](const auto& tp) { return tp.param.name; });

// ---------------------------------------------------------------------------
// Time responses, worked by hand.

TEST(LowPass, StepResponseIsTheBilinearRecursionAndSettlesToOne) {
  // Tustin first order: y_k = p y_{k-1} + n0 (x_k + x_{k-1}), with a = Ts/(2 tau),
  // n0 = a / (1 + a), p = (1 - a)/(1 + a). For a unit step from rest,
  // y_k = 1 - (1 - n0) p^k.
  const double tau = 0.1, ts = 0.005, a = ts / (2 * tau);
  const double n0 = a / (1 + a), p = (1 - a) / (1 + a);
  DiscreteFilter f = DiscreteFilter::LowPass(static_cast<float>(tau), static_cast<float>(ts));
  EXPECT_NEAR(f.num()[0], n0, 1e-7);
  EXPECT_NEAR(f.num()[1], n0, 1e-7);
  EXPECT_NEAR(f.den()[1], -p, 1e-7);
  EXPECT_EQ(f.num()[2], 0.0f);
  EXPECT_EQ(f.den()[2], 0.0f);
  double y = 0;
  for (int k = 0; k <= 400; ++k) {
    y = f.Update(1.0f);
    ASSERT_NEAR(y, 1.0 - (1.0 - n0) * std::pow(p, k), 2e-6) << "k = " << k;
    if (k == 20) {
      EXPECT_NEAR(y, 1.0 - std::exp(-1.0), 0.015);  // t = tau
    }
  }
  EXPECT_NEAR(y, 1.0, 5e-6);  // 20 tau (float coefficients: DC gain 1 to ~2e-6)
}

TEST(HighPass, IsOneMinusTheLowPass) {
  DiscreteFilter lp = DiscreteFilter::LowPass(0.1f, 0.005f);
  DiscreteFilter hp = DiscreteFilter::HighPass(0.1f, 0.005f);
  for (int k = 0; k < 300; ++k) {
    const float x = std::sin(0.05f * static_cast<float>(k)) + (k > 100 ? 1.0f : 0.0f);
    ASSERT_NEAR(hp.Update(x), x - lp.Update(x), 2e-6f) << k;
  }
}

TEST(Derivative2, OfARampIsItsSlope) {
  // SD(s) ~ s at low frequency, and the bilinear image keeps the ramp
  // response exact in steady state: lim (1 - z^-1) H(z) Ts z^-1 / (1 - z^-1)^2 = 1.
  DiscreteFilter f = DiscreteFilter::Derivative2(50.0f, 2.0f, 0.005f);
  float y = 0.0f;
  for (int k = 0; k < 600; ++k) y = f.Update(2.5f * 0.005f * static_cast<float>(k));
  EXPECT_NEAR(y, 2.5f, 1e-3f);
}

TEST(Derivative2, OfASlowSineIsItsDerivative) {
  // 1 Hz through omega_SD = 50 rad/s, zeta = 2: the output is the derivative
  // 2 pi cos(2 pi t) scaled and delayed by SD(j 2 pi) / (j 2 pi), |.| = 0.97.
  DiscreteFilter f = DiscreteFilter::Derivative2(50.0f, 2.0f, 0.005f);
  const double w = 2 * kPi, ts = 0.005;
  const cd h = cd(50.0 * 50.0) * cd(0, w) / (cd(-w * w) + cd(0, 2 * 2 * 50.0 * w) + cd(50.0 * 50.0));
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    const double t = k * ts;
    const float y = f.Update(static_cast<float>(std::sin(w * t)));
    if (t > 2.0) {  // transients gone (slowest pole ~13 rad/s)
      const double expected = std::abs(h) * std::sin(w * t + std::arg(h));
      worst = std::max(worst, std::fabs(y - expected));
    }
  }
  EXPECT_LT(worst, 0.02 * w);
}

TEST(CommandFilter, ZeroTimeConstantIsAnExactPassThrough) {
  DiscreteFilter f = DiscreteFilter::CommandFilter(0.0f, 0.005f);
  EXPECT_TRUE(f.Valid());
  EXPECT_EQ(f.num()[0], 1.0f);
  EXPECT_EQ(f.num()[1], 0.0f);
  EXPECT_EQ(f.num()[2], 0.0f);
  EXPECT_EQ(f.den()[1], 0.0f);
  EXPECT_EQ(f.den()[2], 0.0f);
  unsigned state = 12345u;
  for (int k = 0; k < 1000; ++k) {
    state = state * 1664525u + 1013904223u;
    const float x = static_cast<float>(state) * 1e-9f - 2.0f;
    ASSERT_EQ(f.Update(x), x);  // bit for bit
  }
}

TEST(DiscreteFilter, InvalidInputsGiveAFlaggedPassThrough) {
  EXPECT_FALSE(DiscreteFilter::LowPass(0.1f, 0.0f).Valid());
  EXPECT_FALSE(DiscreteFilter::LowPass(0.1f, -0.005f).Valid());
  EXPECT_FALSE(DiscreteFilter::HighPass(0.0f, 0.005f).Valid());
  EXPECT_FALSE(DiscreteFilter::Derivative2(0.0f, 2.0f, 0.005f).Valid());
  EXPECT_FALSE(DiscreteFilter::Derivative2(50.0f, 0.0f, 0.005f).Valid());
  EXPECT_FALSE(DiscreteFilter::FromContinuous(0, 0, 1, 0, 0, 0, 0.005f).Valid());  // zero denominator
  DiscreteFilter bad = DiscreteFilter::FromContinuous(0, 0, 1, 0, 0, 0, 0.005f);
  EXPECT_EQ(bad.Update(1.25f), 1.25f);
  DiscreteFilter def;
  EXPECT_TRUE(def.Valid());
  EXPECT_EQ(def.Update(-3.5f), -3.5f);
}

}  // namespace
}  // namespace xvert::ctrl
