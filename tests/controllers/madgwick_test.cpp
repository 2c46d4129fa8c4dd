// Tests of Madgwick's IMU filter (34) (controllers/src/madgwick.cpp).
//
// Convergence rate, by hand. At hover the estimate q = q_hover (x) r(n, theta)
// with n = [0, n_y, n_z] (a pure tilt) predicts the down direction
// g = R(q)^T e_z = [-cos th, n_z sin th, -n_y sin th] against the measured
// a = [-1, 0, 0]; the objective 1/2 |g - a|^2 = 1 - cos th. Of Madgwick's
// gradient s = J^T f, the part tangent to the unit sphere has norm 2 sin th (a
// rotation d th moves q by d th / 2) and the radial part, removed again by
// the normalisation, is q . s = 2 (1 - cos th) - 2 f_2 = 2 (1 - cos th + n_y sin th):
// Madgwick's third row of J, [0, -4q1, -4q2, 0], is that of 2 (1/2 - q1^2 - q2^2),
// not of the homogeneous q0^2 - q1^2 - q2^2 + q3^2, and differs from it by the
// radial -2 q. A step of beta along s / |s| therefore turns the estimate at
//
//   d th / dt = -2 beta sin th / sqrt(sin^2 th + (1 - cos th + n_y sin th)^2).
//
// For n_y = 0 that is -2 beta cos(th / 2), the "2 beta rad/s" rule, and it
// integrates to asinh(tan(th/2)) = asinh(tan(th0/2)) - beta t (30 deg in 5.30 s
// at beta = 0.05). A tilt in the pitch plane (n_y = +-1) is slower, about
// sqrt(2) beta near zero: 30 deg takes 7.9 s (n_y = 1) or 6.9 s (n_y = -1).
#include "xvert/ctrl/madgwick.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace xvert::ctrl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr float kG = 9.8065f;
const Quatf kHover{0.70710678f, 0.0f, 0.70710678f, 0.0f};

Quatf AxisAngle(Vec3f axis, double angle) {
  const float n = Norm(axis);
  const float s = static_cast<float>(std::sin(angle / 2));
  return {static_cast<float>(std::cos(angle / 2)), s * axis.x / n, s * axis.y / n, s * axis.z / n};
}

// Angle of the rotation between two attitudes.
double AngleBetween(Quatf a, Quatf b) {
  const Quatf e = Conjugate(a) * b;
  return 2.0 * std::atan2(static_cast<double>(Norm(e.Vec())), std::fabs(static_cast<double>(e.w)));
}

// Tilt between the "up" directions of two attitudes (what an accelerometer can see).
double TiltBetween(Quatf a, Quatf b) {
  const Vec3f ua = UpInBody(a), ub = UpInBody(b);
  return std::acos(std::fmin(1.0, static_cast<double>(Dot(ua, ub))));
}

// The scalar ODE above, integrated finely (RK4). Returns theta(t), or with
// t < 0 the time at which theta falls below 0.1 deg.
double Integrate(double theta0, double n_y, double beta, double t) {
  auto rate = [&](double th) {
    const double s = std::sin(th), r = 1.0 - std::cos(th) + n_y * s;
    return th <= 0.0 ? 0.0 : -2.0 * beta * s / std::sqrt(s * s + r * r);
  };
  const double h = 1e-3;
  double th = theta0, time = 0.0;
  while (t < 0.0 ? th > 0.1 * kDeg : time < t - 1e-12) {
    const double step = t < 0.0 ? h : std::min(h, t - time);
    const double k1 = rate(th), k2 = rate(th + 0.5 * step * k1), k3 = rate(th + 0.5 * step * k2),
                 k4 = rate(th + step * k3);
    th = std::max(0.0, th + step / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4));
    time += step;
  }
  return t < 0.0 ? time : th;
}
double PredictedError(double theta0, double n_y, double beta, double t) { return Integrate(theta0, n_y, beta, t); }
double PredictedTime(double theta0, double n_y, double beta) { return Integrate(theta0, n_y, beta, -1.0); }

TEST(MadgwickRate, OdeReducesToTheClosedFormOutsideThePitchPlane) {
  const double th0 = 30 * kDeg, beta = 0.05;
  for (double t : {1.0, 3.0, 5.0}) {
    const double x = std::asinh(std::tan(th0 / 2)) - beta * t;
    EXPECT_NEAR(PredictedError(th0, 0.0, beta, t), 2.0 * std::atan(std::sinh(x)), 1e-9);
  }
  EXPECT_NEAR(std::asinh(std::tan(th0 / 2)) / beta, 5.297, 1e-3);
  EXPECT_NEAR(PredictedTime(th0, 1.0, beta), 7.91, 0.02);
  EXPECT_NEAR(PredictedTime(th0, -1.0, beta), 6.93, 0.02);
}

struct ConvergenceCase {
  double beta;
  double angle_deg;
  Vec3f axis;  // unit body axis of the initial error, perpendicular to up (body x at hover)
};

class MadgwickConvergenceTest : public ::testing::TestWithParam<ConvergenceCase> {};

TEST_P(MadgwickConvergenceTest, TiltErrorDecaysAtTheRateOfTheNormalisedGradient) {
  const ConvergenceCase c = GetParam();
  const float dt = 0.005f;
  const double theta0 = c.angle_deg * kDeg;
  const double n_y = static_cast<double>(c.axis.y);
  MadgwickImu f({static_cast<float>(c.beta)}, kHover * AxisAngle(c.axis, theta0));
  const Vec3f acc = kG * UpInBody(kHover);  // at rest nose up: +g on body x
  ASSERT_NEAR(acc.x, kG, 1e-5f);
  const double t_end = PredictedTime(theta0, n_y, c.beta);
  // Never faster than 2 beta cos(theta/2), never slower than sqrt(2)/2 of it.
  ASSERT_GE(t_end, std::asinh(std::tan(theta0 / 2)) / c.beta - 0.02);
  int k = 0;
  for (double frac : {0.2, 0.4, 0.6, 0.8, 0.95}) {
    for (; k * 0.005 < frac * t_end; ++k) f.Update({}, acc, dt);
    const double t = k * 0.005;
    EXPECT_NEAR(AngleBetween(f.q(), kHover), PredictedError(theta0, n_y, c.beta, t), 0.3 * kDeg) << "t = " << t;
  }
  for (; k * 0.005 < t_end + 1.0; ++k) f.Update({}, acc, dt);
  // Converged; the normalised step leaves a chatter of about 2 beta Ts.
  EXPECT_LT(AngleBetween(f.q(), kHover), 4 * c.beta * dt + 0.02 * kDeg);
  EXPECT_NEAR(Norm(f.q()), 1.0f, 1e-6f);
}

INSTANTIATE_TEST_SUITE_P(Cases, MadgwickConvergenceTest,
                         ::testing::Values(ConvergenceCase{0.05, 30.0, {0, 0, 1}},  // paper's beta_CF: 5.3 s
                                           ConvergenceCase{0.05, 30.0, {0, 1, 0}},  // pitch plane: 7.9 s
                                           ConvergenceCase{0.05, 30.0, {0, -1, 0}},
                                           ConvergenceCase{0.05, 30.0, {0, 0.70710678f, -0.70710678f}},
                                           ConvergenceCase{0.2, 60.0, {0, 0.6f, 0.8f}}));

TEST(Madgwick, HeadingAboutGravityIsNotCorrected) {
  // An error about the up axis (body x at hover) is invisible to the
  // accelerometer: the estimate must keep it, not wander.
  const Quatf q0 = kHover * AxisAngle({1, 0, 0}, 20 * kDeg);
  MadgwickImu f({0.05f}, q0);
  const Vec3f acc = kG * UpInBody(kHover);
  for (int k = 0; k < 1000; ++k) f.Update({}, acc, 0.005f);
  EXPECT_NEAR(AngleBetween(f.q(), kHover), 20 * kDeg, 1e-3);
  EXPECT_LT(TiltBetween(f.q(), kHover), 1e-3);
}

TEST(Madgwick, GyroOnlyIntegratesAConstantBodyRate) {
  // beta = 0: q_k = normalise(q_{k-1} (x) [1, w Ts / 2]), i.e. a rotation of
  // 2 atan(|w| Ts / 2) per step about w, in body axes (right product).
  const Vec3f w{0.3f, -0.8f, 0.5f};
  const float dt = 0.005f;
  const int n = 400;  // 2 s
  MadgwickImu f({0.0f}, kHover);
  for (int k = 0; k < n; ++k) f.Update(w, {}, dt);
  const double wn = static_cast<double>(Norm(w));
  const Quatf exact_discrete = kHover * AxisAngle(w, n * 2.0 * std::atan(wn * dt / 2));
  const Quatf analytic = kHover * AxisAngle(w, wn * n * dt);
  for (Quatf ref : {exact_discrete, analytic}) {
    EXPECT_NEAR(f.q().w, ref.w, 1e-4f);
    EXPECT_NEAR(f.q().x, ref.x, 1e-4f);
    EXPECT_NEAR(f.q().y, ref.y, 1e-4f);
    EXPECT_NEAR(f.q().z, ref.z, 1e-4f);
  }
  // The left product (w in NED axes) would be far away.
  const Quatf wrong = AxisAngle(w, wn * n * dt) * kHover;
  EXPECT_GT(AngleBetween(f.q(), wrong), 0.3);
}

TEST(Madgwick, ZeroAccelerometerNormSkipsTheCorrection) {
  const Vec3f w{0.2f, 0.1f, -0.4f};
  MadgwickImu with_beta({0.05f}, kHover);
  MadgwickImu gyro_only({0.0f}, kHover);
  for (int k = 0; k < 200; ++k) {
    const Quatf a = with_beta.Update(w, {0.0f, 0.0f, 0.0f}, 0.005f);
    const Quatf b = gyro_only.Update(w, {}, 0.005f);
    ASSERT_TRUE(IsFinite(a));
    ASSERT_EQ(a.w, b.w);
    ASSERT_EQ(a.x, b.x);
    ASSERT_EQ(a.y, b.y);
    ASSERT_EQ(a.z, b.z);
  }
}

TEST(Madgwick, UpsideDownReadingDoesNotProduceNaN) {
  // Estimate nose up, reading nose down: the gradient is radial (a maximum of
  // F), its tangent part zero. Nothing may blow up.
  MadgwickImu f({0.05f}, kHover);
  for (int k = 0; k < 200; ++k) {
    const Quatf q = f.Update({}, {-kG, 0.0f, 0.0f}, 0.005f);
    ASSERT_TRUE(IsFinite(q));
    ASSERT_NEAR(Norm(q), 1.0f, 1e-5f);
  }
}

TEST(Madgwick, TracksARotationWithAConsistentAccelerometer) {
  // True attitude turning at a constant body rate; the accelerometer reads
  // the up direction of the true attitude. The estimate must stay on it.
  const Vec3f w{0.0f, 0.5f, 0.2f};
  const float dt = 0.005f;
  Quatf truth = kHover;
  MadgwickImu f({0.05f}, truth);
  const Quatf step = AxisAngle(w, static_cast<double>(Norm(w)) * dt);
  for (int k = 0; k < 1000; ++k) {
    truth = Normalized(truth * step);
    f.Update(w, kG * UpInBody(truth), dt);
  }
  EXPECT_LT(AngleBetween(f.q(), truth), 0.5 * kDeg);
}

TEST(Madgwick, ValidateRejectsBadBeta) {
  EXPECT_TRUE(MadgwickImu::Params{0.05f}.Validate());
  EXPECT_TRUE(MadgwickImu::Params{0.0f}.Validate());
  EXPECT_FALSE(MadgwickImu::Params{-0.01f}.Validate());
  EXPECT_FALSE(MadgwickImu::Params{std::nanf("")}.Validate());
}

}  // namespace
}  // namespace xvert::ctrl
