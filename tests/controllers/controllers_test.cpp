// Tests of the portable attitude and velocity laws (controllers/): mixer
// (1)/(54), velocity law (49)-(50), BNC (51)-(53), NDI (55)-(56), INDI
// (57)-(59) and the FlightController's configuration checks. Expected values
// are computed here from the paper's formulas (Athayde et al., Robotics
// 2024, Section 3), in double, and signs are checked against the plant model.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <tuple>

#include "xvert/ctrl/bnc.hpp"
#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/ctrl/indi.hpp"
#include "xvert/ctrl/mixer.hpp"
#include "xvert/ctrl/ndi.hpp"
#include "xvert/ctrl/velocity_controller.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/model.hpp"
#include "xvert/sim/trim.hpp"

namespace xvert {
namespace {

using ctrl::Actuators;
using ctrl::ControlInputs;
using ctrl::ControllerKind;
using ctrl::Quatf;
using ctrl::Vec3f;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const std::string kConfig = std::string(XVERT_SOURCE_DIR) + "/config/";

// The vehicle, its trim and the controller's model, loaded once per process.
struct Setup {
  sim::VehicleParams vehicle;
  sim::HoverTrim trim;
  ctrl::ControlModel model;  // with the preset's G diagonal (the paper's (48))
  sim::GainPreset gains;
};

const Setup& S() {
  static const Setup s = [] {
    Setup r;
    r.vehicle = sim::LoadVehicle(kConfig + "xvert.yaml");
    r.trim = sim::SolveHoverTrim(sim::VehicleModel(r.vehicle));
    r.gains = sim::LoadGains(kConfig + "gains/sim.yaml");
    r.model = sim::MakeControlModel(r.vehicle, r.trim, r.gains.g_diag);
    return r;
  }();
  return s;
}

ctrl::FlightControllerParams FcParams(ControllerKind kind) {
  ctrl::FlightControllerParams p;
  p.kind = kind;
  p.dt_s = S().gains.dt_s;
  p.model = S().model;
  p.madgwick = S().gains.madgwick;
  p.vertical = S().gains.vertical;
  p.velocity = S().gains.velocity;
  p.bnc = S().gains.bnc;
  p.ndi = S().gains.ndi;
  p.indi = S().gains.indi;
  return p;
}

Quatf ToF(const Eigen::Vector4d& q) {
  return {static_cast<float>(q[0]), static_cast<float>(q[1]), static_cast<float>(q[2]), static_cast<float>(q[3])};
}
Eigen::Vector4d ToD(Quatf q) { return {q.w, q.x, q.y, q.z}; }
Vec3f ToF(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

// Hover rotated about a body axis by angle: q_hover (x) q_axis.
Eigen::Vector4d HoverRotated(const Eigen::Vector3d& axis, double angle_rad) {
  return sim::QuatMultiply(sim::HoverQuat(), sim::QuatFromAxisAngle(axis.normalized(), angle_rad));
}

// Vector part of q* (x) q_ref, short way round, in double.
Eigen::Vector3d ErrorVector(const Eigen::Vector4d& q, const Eigen::Vector4d& q_ref) {
  Eigen::Vector4d e = sim::QuatMultiply(Eigen::Vector4d(q[0], -q[1], -q[2], -q[3]), q_ref);
  if (e[0] < 0) e = -e;
  return e.tail<3>();
}

// The plant's angular acceleration at hover for a command, with the rotors
// at the speeds they settle at for their throttles (the static counterpart of
// (44), as the numerical G uses).
Eigen::Vector3d PlantAngularAcceleration(const Actuators& a) {
  const sim::VehicleModel model(S().vehicle);
  sim::StateVector x = sim::HoverState(S().trim.omega0_radps);
  x[sim::StateIndex::kOmegaR] = sim::SteadyOmega(model, a.tau_right);
  x[sim::StateIndex::kOmegaL] = sim::SteadyOmega(model, a.tau_left);
  const sim::PlantInput u{a.delta_right_rad, a.delta_left_rad, a.tau_right, a.tau_left};
  return model.Derivative(x, u).segment<3>(sim::StateIndex::kW);
}

// ---------------------------------------------------------------------------
// Mixer (1)/(54).

TEST(Mixer, FromSidesIsEquation54) {
  const ControlInputs u = ctrl::FromSides({0.3f, 0.1f, 0.9f, 0.7f});
  EXPECT_FLOAT_EQ(u.delta_a_rad, 0.1f);  // (dR - dL) / 2
  EXPECT_FLOAT_EQ(u.delta_e_rad, 0.2f);  // (dR + dL) / 2
  EXPECT_FLOAT_EQ(u.tau_r, 0.1f);        // (tR - tL) / 2
  EXPECT_FLOAT_EQ(u.tau_t, 0.8f);        // (tR + tL) / 2
}

TEST(Mixer, RoundTripsBothWays) {
  const Actuators a{-0.41f, 0.27f, 0.93f, 0.12f};
  const Actuators b = ctrl::ToSides(ctrl::FromSides(a));
  EXPECT_NEAR(b.delta_right_rad, a.delta_right_rad, 1e-6f);
  EXPECT_NEAR(b.delta_left_rad, a.delta_left_rad, 1e-6f);
  EXPECT_NEAR(b.tau_right, a.tau_right, 1e-6f);
  EXPECT_NEAR(b.tau_left, a.tau_left, 1e-6f);
  const ControlInputs u{0.05f, -0.2f, 0.03f, 0.83f};
  const ControlInputs v = ctrl::FromSides(ctrl::ToSides(u));
  EXPECT_NEAR(v.delta_a_rad, u.delta_a_rad, 1e-6f);
  EXPECT_NEAR(v.delta_e_rad, u.delta_e_rad, 1e-6f);
  EXPECT_NEAR(v.tau_r, u.tau_r, 1e-6f);
  EXPECT_NEAR(v.tau_t, u.tau_t, 1e-6f);
  // A positive aileron raises the right elevon relative to the left.
  const Actuators s = ctrl::ToSides({0.1f, 0.0f, 0.0f, 0.5f});
  EXPECT_FLOAT_EQ(s.delta_right_rad, 0.1f);
  EXPECT_FLOAT_EQ(s.delta_left_rad, -0.1f);
}

TEST(Mixer, SaturatesAndNeutralisesNonFinite) {
  const float dmax = 0.681f;
  const Actuators s = ctrl::Saturate({2.0f, -2.0f, 1.5f, -0.5f}, dmax);
  EXPECT_FLOAT_EQ(s.delta_right_rad, dmax);
  EXPECT_FLOAT_EQ(s.delta_left_rad, -dmax);
  EXPECT_FLOAT_EQ(s.tau_right, 1.0f);
  EXPECT_FLOAT_EQ(s.tau_left, 0.0f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const Actuators n = ctrl::Saturate({nan, inf, nan, -inf}, dmax);
  EXPECT_EQ(n.delta_right_rad, 0.0f);
  EXPECT_EQ(n.delta_left_rad, 0.0f);
  EXPECT_EQ(n.tau_right, 0.0f);
  EXPECT_EQ(n.tau_left, 0.0f);
  const Actuators in{0.2f, -0.3f, 0.4f, 0.6f};
  const Actuators same = ctrl::Saturate(in, dmax);
  EXPECT_EQ(same.delta_right_rad, in.delta_right_rad);
  EXPECT_EQ(same.tau_left, in.tau_left);
}

// ---------------------------------------------------------------------------
// Velocity law (49)-(50) and the throttle inversion.

TEST(VelocityLaw, IsEquation49ByHand) {
  const ctrl::ControlModel& m = S().model;
  const ctrl::VelocityGains g = S().gains.velocity;
  ASSERT_FLOAT_EQ(g.k_pd, 18.0f);
  ASSERT_FLOAT_EQ(g.k_u, 8.0f);
  ctrl::Estimate est;
  est.q = ToF(HoverRotated({0, 1, 0}, 10 * kDeg));  // nose 10 deg off the vertical
  est.pd_m = -1.8f;
  est.u_mps = 0.1f;
  ctrl::Reference ref;
  ref.pd_m = -2.0f;
  ref.u_mps = 0.3f;
  EXPECT_NEAR(ctrl::NoseUpCosine(est.q), std::cos(10 * kDeg), 1e-6);
  const double f = 0.22 * std::cos(10 * kDeg) * (9.8065 - 18.0 * (-0.2)) + 0.22 * 8.0 * 0.2;  // 3.2566 N
  EXPECT_NEAR(ctrl::DesiredThrust(m, g, est, ref), f, 1e-5 * f);
}

TEST(VelocityLaw, ClampsToTheBoundsOf50) {
  const ctrl::ControlModel& m = S().model;
  const double r = 0.0625, rho = 1.225;
  const double k_t = 4 / (kPi * kPi) * rho * std::pow(r, 4) * 0.1342;
  const double f_min = rho * kPi * r * r * 7.0 * 7.0;                    // 0.7366 N
  const double f_max = 2 * 0.95 * k_t * 1367.665 * 1367.665;             // 3.613 N
  EXPECT_NEAR(m.MinThrust(), f_min, 1e-5 * f_min);
  EXPECT_NEAR(m.MaxThrust(), f_max, 1e-4 * f_max);
  ctrl::Estimate est;
  ctrl::Reference ref;
  est.pd_m = -2.0f;
  ref.pd_m = 3.0f;  // far below: the law asks for negative thrust
  EXPECT_FLOAT_EQ(ctrl::DesiredThrust(m, S().gains.velocity, est, ref), m.MinThrust());
  ref.pd_m = -12.0f;  // far above
  EXPECT_FLOAT_EQ(ctrl::DesiredThrust(m, S().gains.velocity, est, ref), m.MaxThrust());
  ref.pd_m = -2.0f;
  ref.u_mps = -50.0f;
  EXPECT_FLOAT_EQ(ctrl::DesiredThrust(m, S().gains.velocity, est, ref), m.MinThrust());
}

TEST(VelocityLaw, ThrottleInversionReproducesHoverTrim) {
  const ctrl::ControlModel& m = S().model;
  const double t0 = S().trim.thrust_per_rotor_n;
  const float tau = ctrl::CollectiveThrottle(m, static_cast<float>(2 * t0));
  EXPECT_NEAR(tau, 0.831, 0.01 * 0.831);
  EXPECT_NEAR(tau, S().trim.tau_t0, 2e-5);
  EXPECT_NEAR(m.OmegaForThrust(static_cast<float>(t0)), S().trim.omega0_radps, 1e-3);
  EXPECT_NEAR(m.ThrottleForOmega(m.omega_max_radps), 1.0, 2e-5);  // Omega_max is the tau = 1 steady state
  EXPECT_EQ(m.OmegaForThrust(0.0f), 0.0f);
  EXPECT_EQ(m.OmegaForThrust(-1.0f), 0.0f);
}

// ---------------------------------------------------------------------------
// Attitude laws: signs, checked on the plant.

enum class Axis { kRoll = 0, kPitch = 1, kYaw = 2 };

const char* Name(Axis a) { return a == Axis::kRoll ? "Roll" : (a == Axis::kPitch ? "Pitch" : "Yaw"); }

// The command of one law, from rest (w = 0), for a positive error of
// `angle` about a body axis, i.e. the estimate is q_ref rotated by -angle.
Actuators AttitudeCommand(ControllerKind kind, Axis axis, double angle_rad, const ctrl::ControlModel& m) {
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  e[static_cast<int>(axis)] = 1.0;
  ctrl::Estimate est;
  est.q = ToF(HoverRotated(e, -angle_rad));
  ctrl::Reference ref;
  ref.pd_m = -2.0f;
  const float thrust = static_cast<float>(2 * S().trim.thrust_per_rotor_n);
  const float tau_t = ctrl::CollectiveThrottle(m, thrust);
  switch (kind) {
    case ControllerKind::kBnc: {
      ctrl::Bnc bnc;
      bnc.Configure(S().gains.bnc);
      return bnc.Update(m, est, ref, thrust);
    }
    case ControllerKind::kNdi: {
      ctrl::Ndi ndi;
      ndi.Configure(S().gains.ndi);
      const Vec3f u = ndi.Update(m, est, ref);
      return ctrl::ToSides({u.x, u.y, u.z, tau_t});
    }
    case ControllerKind::kIndi: {
      ctrl::Indi indi;
      indi.Configure(S().gains.indi, S().gains.dt_s);
      const Vec3f u = indi.Update(m, est, ref, {});
      return ctrl::ToSides({u.x, u.y, u.z, tau_t});
    }
  }
  return {};
}

class RestoringTest : public ::testing::TestWithParam<std::tuple<ControllerKind, Axis>> {};

TEST_P(RestoringTest, PositiveErrorGivesTheCommandGSaysAndThePlantTurnsBack) {
  const auto [kind, axis] = GetParam();
  const int i = static_cast<int>(axis);
  const ctrl::ControlModel& m = S().model;
  const Actuators a = AttitudeCommand(kind, axis, 5 * kDeg, m);
  const ControlInputs u = ctrl::FromSides(a);
  const float cmd[3] = {u.delta_a_rad, u.delta_e_rad, u.tau_r};
  // A positive error asks for a positive angular acceleration about the
  // axis; with every G_ii < 0 (48) that is a negative input.
  ASSERT_LT(m.g_diag[i], 0.0f);
  EXPECT_LT(cmd[i], 0.0f) << "input " << i;
  const Eigen::Vector3d wdot = PlantAngularAcceleration(a);
  EXPECT_GT(wdot[i], 0.0) << "plant w_dot = " << wdot.transpose();
  for (int j = 0; j < 3; ++j) {
    if (j == i) continue;
    // NDI and INDI invert a diagonal G: the other inputs stay neutral. (The
    // BNC also moves the elevons for a yaw demand, (53), to cancel the roll
    // of the rotor torque difference Q_R - Q_L.)
    if (kind != ControllerKind::kBnc) {
      EXPECT_LT(std::fabs(cmd[j]), 1e-3f * std::fabs(cmd[i]) + 1e-7f) << "input " << j;
    }
    // On the plant the response is mainly about the commanded axis.
    EXPECT_LT(std::fabs(wdot[j]), 0.1 * wdot[i]) << "plant w_dot = " << wdot.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(AllLaws, RestoringTest,
                         ::testing::Combine(::testing::Values(ControllerKind::kBnc, ControllerKind::kNdi,
                                                              ControllerKind::kIndi),
                                            ::testing::Values(Axis::kRoll, Axis::kPitch, Axis::kYaw)),
                         [](const auto& tp) {
                           return std::string(ctrl::ToString(std::get<0>(tp.param))) +
                                  Name(std::get<1>(tp.param));
                         });

// NDI inverts G: told the plant's own (numerical) G, it must produce on the
// plant the angular acceleration it asked for.
class NdiRealisationTest : public ::testing::TestWithParam<Axis> {};

TEST_P(NdiRealisationTest, WithThePlantsGTheDemandedAccelerationIsObtained) {
  const int i = static_cast<int>(GetParam());
  const Eigen::Vector3d g = S().trim.g_numeric.diagonal();
  const ctrl::ControlModel m = sim::MakeControlModel(S().vehicle, S().trim, g);
  const Actuators a = AttitudeCommand(ControllerKind::kNdi, GetParam(), 5 * kDeg, m);
  const Eigen::Vector3d e = ErrorVector(HoverRotated(Eigen::Vector3d::Unit(i), -5 * kDeg), sim::HoverQuat());
  const double wdot_d = S().gains.ndi.k_w[i] * S().gains.ndi.k_q[i] * e[i];  // (55) at w = 0
  const Eigen::Vector3d wdot = PlantAngularAcceleration(a);
  EXPECT_NEAR(wdot[i], wdot_d, 0.05 * std::fabs(wdot_d)) << "plant w_dot = " << wdot.transpose();
}

INSTANTIATE_TEST_SUITE_P(Axes, NdiRealisationTest, ::testing::Values(Axis::kRoll, Axis::kPitch, Axis::kYaw),
                         [](const auto& tp) { return std::string(Name(tp.param)); });

// BNC (51)-(53): the moments m_d = J (K_ap q_err - K_ad w) must be what the
// plant gets, i.e. w_dot = K_ap q_err at rest.
//
// Inverting (53), each side's elevon moment per radian is c_x T_i / (pi R^2)
// (c_y likewise); SolveHoverTrim derives c_x and c_y to match the plant, so
// the BNC obtains the moments it asks for (yaw through the thrust split (52)).
class BncRealisationTest : public ::testing::TestWithParam<Axis> {};

TEST_P(BncRealisationTest, DemandedMomentIsObtainedOnThePlant) {
  const int i = static_cast<int>(GetParam());
  const Actuators a = AttitudeCommand(ControllerKind::kBnc, GetParam(), 2 * kDeg, S().model);
  const Eigen::Vector3d e = ErrorVector(HoverRotated(Eigen::Vector3d::Unit(i), -2 * kDeg), sim::HoverQuat());
  const double wdot_d = S().gains.bnc.k_ap[i] * e[i];  // J^-1 m_d at w = 0
  const Eigen::Vector3d wdot = PlantAngularAcceleration(a);
  EXPECT_NEAR(wdot[i] / wdot_d, 1.0, 0.1) << "plant w_dot = " << wdot.transpose() << ", demanded " << wdot_d;
}

INSTANTIATE_TEST_SUITE_P(Axes, BncRealisationTest, ::testing::Values(Axis::kRoll, Axis::kPitch, Axis::kYaw),
                         [](const auto& tp) { return std::string(Name(tp.param)); });

TEST(Bnc, ThrustSplitIsEquation52) {
  // A pure yaw demand m_d,Z: T_L - T_R = m_d,Z / d_p,y, T_L + T_R = F_d.
  const ctrl::ControlModel& m = S().model;
  ctrl::Bnc bnc;
  bnc.Configure({{0, 0, 700}, {0, 0, 0}});
  ctrl::Estimate est;
  est.q = ToF(HoverRotated({0, 0, 1}, -4 * kDeg));
  const ctrl::Reference ref;
  const float f = 2.5f;
  const Actuators a = bnc.Update(m, est, ref, f);
  const Eigen::Vector3d e = ErrorVector(ToD(est.q), sim::HoverQuat());
  const Eigen::Vector3d md = S().vehicle.inertia_kgm2 * Eigen::Vector3d(0, 0, 700 * e.z());
  // Thrusts back from the throttles through the same steady state.
  const sim::VehicleModel plant(S().vehicle);
  const double w_l = sim::SteadyOmega(plant, a.tau_left), w_r = sim::SteadyOmega(plant, a.tau_right);
  const double t_l = plant.k_thrust() * w_l * w_l, t_r = plant.k_thrust() * w_r * w_r;
  EXPECT_NEAR(t_l + t_r, f, 1e-3 * f);
  EXPECT_NEAR(t_l - t_r, md.z() / 0.144, 1e-3 * std::fabs(md.z() / 0.144) + 1e-5);
}

// ---------------------------------------------------------------------------
// NDI (55)-(56) by hand.

TEST(Ndi, LawIsGInverseOfDesiredMinusF) {
  const ctrl::ControlModel& m = S().model;
  ctrl::Ndi::Params p;
  p.k_w = {10, 50, 10};
  p.k_q = {5, 20, 5};
  ctrl::Ndi ndi;
  ndi.Configure(p);
  const Eigen::Vector4d q = HoverRotated(Eigen::Vector3d(0.3, 0.8, -0.5), 12 * kDeg);
  const Eigen::Vector3d w(0.4, -0.2, 0.3), w_ref(0.05, 0.0, -0.1);
  const Eigen::Vector4d q_ref = HoverRotated(Eigen::Vector3d(1, 0, 0), 3 * kDeg);
  ctrl::Estimate est;
  est.q = ToF(q);
  est.w_radps = ToF(w);
  ctrl::Reference ref;
  ref.q = ToF(q_ref);
  ref.w_radps = ToF(w_ref);
  const Vec3f u = ndi.Update(m, est, ref);

  const Eigen::Vector3d kw(10, 50, 10), kq(5, 20, 5);
  const Eigen::Vector3d wdot_d = kw.cwiseProduct(kq.cwiseProduct(ErrorVector(q, q_ref)) - (w - w_ref));  // (55)
  const Eigen::Matrix3d& j = S().vehicle.inertia_kgm2;
  const Eigen::Vector3d f = j.inverse() * (-w.cross(j * w));  // (46)
  ASSERT_LT((S().gains.g_diag - sim::PaperGDiagonal()).norm(), 1e-12);  // sim.yaml holds (48)
  const Eigen::Vector3d expected = (wdot_d - f).cwiseQuotient(S().gains.g_diag);  // (56)
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(u[i], expected[i], 2e-5 * std::fabs(expected[i]) + 1e-7) << i;
  // F is not negligible here: the test would see it missing.
  EXPECT_GT(f.norm() / wdot_d.norm(), 1e-3);
}

// ---------------------------------------------------------------------------
// INDI (57)-(59).

class IndiIncrementTest : public ::testing::TestWithParam<float> {};  // lambda

TEST_P(IndiIncrementTest, WithoutCommandFilterUkIsUprevPlusLambdaGInverseOfTheDifference) {
  const float lambda = GetParam();
  const ctrl::ControlModel& m = S().model;
  const float dt = 0.005f;
  ctrl::Indi::Params p;
  p.k_w = {10, 12, 8};
  p.k_q = {5, 6, 4};
  p.omega_sd_radps = 50.0f;
  p.zeta_sd = 2.0f;
  p.tau_cf_s = 0.0f;
  p.lambda = lambda;
  ASSERT_EQ(p.Validate(dt), nullptr);
  ctrl::Indi indi;
  indi.Configure(p, dt);
  const Vec3f gyr0{0.1f, -0.2f, 0.05f};
  Vec3f u_prev{0.01f, -0.02f, 0.003f};
  indi.Reset(gyr0, u_prev);
  // An independent estimate of w_dot (58) from the same gyro samples.
  ctrl::DiscreteFilter sd[3];
  for (int i = 0; i < 3; ++i) {
    sd[i] = ctrl::DiscreteFilter::Derivative2(50.0f, 2.0f, dt);
    sd[i].ResetTo(gyr0[i]);
  }
  ctrl::Reference ref;
  for (int k = 0; k < 40; ++k) {
    const float t = static_cast<float>(k) * dt;
    const Vec3f gyr{0.1f + 0.5f * t, -0.2f + 0.3f * std::sin(20.0f * t), 0.05f - 0.8f * t * t};
    ctrl::Estimate est;
    est.q = ToF(HoverRotated(Eigen::Vector3d(0.2, 1.0, 0.4), 0.1 + 0.5 * t));
    est.w_radps = gyr;
    const Vec3f u = indi.Update(m, est, ref, gyr);
    Vec3f wdot_hat;
    for (int i = 0; i < 3; ++i) wdot_hat[i] = sd[i].Update(gyr[i]);
    const Vec3f wdot_d = ctrl::DesiredAngularAcceleration(p.k_w, p.k_q, est, ref);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(indi.angular_acceleration()[i], wdot_hat[i], 1e-5f) << "k " << k;
      const float expected = u_prev[i] + lambda * (wdot_d[i] - wdot_hat[i]) / m.g_diag[i];  // (57)
      ASSERT_NEAR(u[i], expected, 1e-5f * (1.0f + std::fabs(expected))) << "k " << k << " axis " << i;
    }
    // What the actuators applied (here: a made-up saturation) is u_{k-1}.
    u_prev = {ctrl::Clamp(u.x, -0.02f, 0.02f), u.y, 0.5f * u.z};
    indi.CommitApplied(u_prev);
  }
}

INSTANTIATE_TEST_SUITE_P(Lambdas, IndiIncrementTest, ::testing::Values(1.0f, 0.2f));

TEST(Indi, CommandFilterFiltersTheSum) {
  // tau_CF = 0.01 s at 200 Hz: the bilinear first-order low-pass has
  // n0 = a / (1 + a), a = Ts / (2 tau) = 0.25, so from rest at u0 = 0 the first
  // output is 0.2 (u_prev + du).
  const ctrl::ControlModel& m = S().model;
  ctrl::Indi indi;
  ctrl::Indi::Params p = S().gains.indi;
  ASSERT_FLOAT_EQ(p.tau_cf_s, 0.01f);
  ASSERT_FLOAT_EQ(p.lambda, 0.2f);
  indi.Configure(p, 0.005f);
  indi.Reset({}, {});
  ctrl::Estimate est;
  est.q = ToF(HoverRotated({0, 1, 0}, -5 * kDeg));
  const ctrl::Reference ref;
  const Vec3f u = indi.Update(m, est, ref, {});
  const Eigen::Vector3d e = ErrorVector(ToD(est.q), sim::HoverQuat());
  const double du = 0.2 * (p.k_w.y * p.k_q.y * e.y()) / S().gains.g_diag.y();  // (57), G_yy = -95.726
  EXPECT_NEAR(u.y, 0.2 * du, 1e-6);
  EXPECT_NEAR(u.x, 0.0, 1e-7);
}

TEST(Indi, AtEquilibriumTheCommandHolds) {
  // w_dot_d = w_dot_hat = 0 (no error, constant rates zero): u stays u_{k-1}.
  const ctrl::ControlModel& m = S().model;
  ctrl::Indi indi;
  indi.Configure(S().gains.indi, 0.005f);
  const Vec3f u0{0.02f, -0.05f, 0.01f};
  indi.Reset({}, u0);
  const ctrl::Estimate est;
  const ctrl::Reference ref;
  for (int k = 0; k < 50; ++k) {
    const Vec3f u = indi.Update(m, est, ref, {});
    indi.CommitApplied(u);
    for (int i = 0; i < 3; ++i) ASSERT_NEAR(u[i], u0[i], 1e-6f);
  }
}

// ---------------------------------------------------------------------------
// Through the FlightController.

class FlightControllerTest : public ::testing::TestWithParam<ControllerKind> {};

TEST_P(FlightControllerTest, PitchErrorGivesNegativeElevatorAndHoverThrottle) {
  ctrl::FlightController fc;
  ASSERT_EQ(fc.Configure(FcParams(GetParam())), nullptr);
  ASSERT_TRUE(fc.configured());
  const Eigen::Vector4d q = HoverRotated({0, 1, 0}, -5 * kDeg);
  fc.Reset(ToF(q), 2.0f);
  ctrl::Sensors z;
  z.acc_mps2 = 9.8065f * ctrl::UpInBody(ToF(q));  // hovering: specific force along "up"
  z.sonar_m = 2.0f;
  ctrl::Reference ref;
  ref.pd_m = static_cast<float>(-2.0 * std::cos(5 * kDeg));  // the altitude it is at
  const ctrl::FlightControllerOutput out = fc.Step(z, ref);
  EXPECT_FALSE(out.ground_idle);
  EXPECT_LT(out.u.delta_e_rad, 0.0f);
  EXPECT_LT(std::fabs(out.u.delta_a_rad), 0.05f * std::fabs(out.u.delta_e_rad));
  // No altitude error: F_d = m g cos(5 deg), shared by two rotors.
  EXPECT_NEAR(out.thrust_demand_n, 0.22 * 9.8065 * std::cos(5 * kDeg), 0.02);
  EXPECT_NEAR(out.u.tau_t, ctrl::CollectiveThrottle(S().model, out.thrust_demand_n), 1e-3);
}

TEST_P(FlightControllerTest, GroundIdleHoldsTheAttitudeLawsAtNeutral) {
  ctrl::FlightController fc;
  ASSERT_EQ(fc.Configure(FcParams(GetParam())), nullptr);
  const Eigen::Vector4d q = HoverRotated({1, 0, 0}, 5 * kDeg);
  fc.Reset(ToF(q), 0.12f);
  ctrl::Sensors z;
  z.acc_mps2 = 9.8065f * ctrl::UpInBody(ToF(q));
  z.gyr_radps = {0.3f, -0.2f, 0.1f};
  z.sonar_m = 0.12f;
  const ctrl::Reference ref;  // P_D,ref = 0: on the ground
  for (int k = 0; k < 20; ++k) {
    const ctrl::FlightControllerOutput out = fc.Step(z, ref);
    ASSERT_TRUE(out.ground_idle);
    EXPECT_EQ(out.u.delta_a_rad, 0.0f);
    EXPECT_EQ(out.u.delta_e_rad, 0.0f);
    EXPECT_EQ(out.u.tau_r, 0.0f);
  }
}

INSTANTIATE_TEST_SUITE_P(AllLaws, FlightControllerTest,
                         ::testing::Values(ControllerKind::kBnc, ControllerKind::kNdi, ControllerKind::kIndi),
                         [](const auto& tp) { return std::string(ctrl::ToString(tp.param)); });

// ---------------------------------------------------------------------------
// Configuration checks.

struct BadParam {
  const char* label;
  void (*mutate)(ctrl::FlightControllerParams&);
  const char* expected;
};

class ConfigureRejectsTest : public ::testing::TestWithParam<BadParam> {};

TEST_P(ConfigureRejectsTest, NamesTheOffendingField) {
  ctrl::FlightControllerParams p = FcParams(ControllerKind::kIndi);
  GetParam().mutate(p);
  ctrl::FlightController fc;
  const char* e = fc.Configure(p);
  ASSERT_NE(e, nullptr);
  EXPECT_STREQ(e, GetParam().expected);
  EXPECT_FALSE(fc.configured());
  // Unconfigured, Step() commands neutral: elevons centred, motors off.
  ctrl::Sensors z;
  z.acc_mps2 = {9.8f, 0, 0};
  ctrl::Reference ref;
  ref.pd_m = -2.0f;
  const ctrl::FlightControllerOutput out = fc.Step(z, ref);
  EXPECT_EQ(out.actuators.delta_right_rad, 0.0f);
  EXPECT_EQ(out.actuators.delta_left_rad, 0.0f);
  EXPECT_EQ(out.actuators.tau_right, 0.0f);
  EXPECT_EQ(out.actuators.tau_left, 0.0f);
}

const float kNan = std::numeric_limits<float>::quiet_NaN();

INSTANTIATE_TEST_SUITE_P(
    Fields, ConfigureRejectsTest,
    ::testing::Values(
        BadParam{"dt_zero", [](ctrl::FlightControllerParams& p) { p.dt_s = 0.0f; }, "dt_s"},
        BadParam{"dt_one", [](ctrl::FlightControllerParams& p) { p.dt_s = 1.0f; }, "dt_s"},
        BadParam{"kind", [](ctrl::FlightControllerParams& p) { p.kind = static_cast<ControllerKind>(7); }, "controller"},
        BadParam{"ground_ref", [](ctrl::FlightControllerParams& p) { p.ground_pd_ref_m = kNan; }, "ground_pd_ref_m"},
        BadParam{"inertia", [](ctrl::FlightControllerParams& p) { p.model.inertia_kgm2 = ctrl::Mat3f{}; }, "inertia"},
        BadParam{"mass", [](ctrl::FlightControllerParams& p) { p.model.mass_kg = -0.2f; }, "mass_kg"},
        BadParam{"k_thrust", [](ctrl::FlightControllerParams& p) { p.model.k_thrust = 0.0f; }, "k_thrust"},
        BadParam{"battery", [](ctrl::FlightControllerParams& p) { p.model.battery_v = kNan; }, "battery_v"},
        BadParam{"cx", [](ctrl::FlightControllerParams& p) { p.model.bnc_cx_m2 = 0.0f; }, "bnc_cx_m2"},
        BadParam{"g_diag", [](ctrl::FlightControllerParams& p) { p.model.g_diag.y = 0.0f; }, "g_diag"},
        BadParam{"thrust_fraction", [](ctrl::FlightControllerParams& p) { p.model.thrust_max_fraction = 1.5f; },
                 "thrust_max_fraction"},
        BadParam{"slip_min", [](ctrl::FlightControllerParams& p) { p.model.slip_min_mps = 50.0f; }, "slip_min_mps"},
        BadParam{"beta", [](ctrl::FlightControllerParams& p) { p.madgwick.beta = -0.1f; }, "beta_cf"},
        BadParam{"alpha", [](ctrl::FlightControllerParams& p) { p.vertical.alpha = 1.5f; }, "alpha_cf"},
        BadParam{"vel_tau", [](ctrl::FlightControllerParams& p) { p.vertical.filter_tau_s = 0.0f; },
                 "velocity_filter_tau_s"},
        BadParam{"k_pd", [](ctrl::FlightControllerParams& p) { p.velocity.k_pd = -1.0f; }, "k_pd"},
        BadParam{"k_u", [](ctrl::FlightControllerParams& p) { p.velocity.k_u = kNan; }, "k_u"},
        BadParam{"k_ap", [](ctrl::FlightControllerParams& p) { p.bnc.k_ap.z = -700.0f; }, "k_ap"},
        BadParam{"k_ad", [](ctrl::FlightControllerParams& p) { p.bnc.k_ad.x = kNan; }, "k_ad"},
        BadParam{"ndi_k_q", [](ctrl::FlightControllerParams& p) { p.ndi.k_q.y = -20.0f; }, "k_q"},
        BadParam{"omega_sd", [](ctrl::FlightControllerParams& p) { p.indi.omega_sd_radps = 700.0f; }, "omega_sd"},
        BadParam{"zeta_sd", [](ctrl::FlightControllerParams& p) { p.indi.zeta_sd = 0.0f; }, "zeta_sd"},
        BadParam{"tau_cf", [](ctrl::FlightControllerParams& p) { p.indi.tau_cf_s = -0.01f; }, "tau_cf"},
        BadParam{"lambda_zero", [](ctrl::FlightControllerParams& p) { p.indi.lambda = 0.0f; }, "lambda"},
        BadParam{"lambda_big", [](ctrl::FlightControllerParams& p) { p.indi.lambda = 1.5f; }, "lambda"}),
    [](const auto& tp) { return std::string(tp.param.label); });

TEST(Configure, AcceptsTheSimPresetForEveryLaw) {
  for (ControllerKind k : {ControllerKind::kBnc, ControllerKind::kNdi, ControllerKind::kIndi}) {
    ctrl::FlightController fc;
    EXPECT_EQ(fc.Configure(FcParams(k)), nullptr) << ctrl::ToString(k);
    EXPECT_TRUE(fc.configured());
    EXPECT_EQ(FcParams(k).Validate(), nullptr);
  }
}

TEST(Validate, EachParamsBlock) {
  ctrl::Bnc::Params bnc;
  EXPECT_EQ(bnc.Validate(), nullptr);
  bnc.k_ad.y = -1.0f;
  EXPECT_STREQ(bnc.Validate(), "k_ad");

  ctrl::Ndi::Params ndi;
  EXPECT_EQ(ndi.Validate(), nullptr);
  ndi.k_w.x = kNan;
  EXPECT_STREQ(ndi.Validate(), "k_w");

  ctrl::Indi::Params indi;
  EXPECT_EQ(indi.Validate(0.005f), nullptr);
  indi.omega_sd_radps = 3.14159265f / 0.005f + 1.0f;  // above Nyquist
  EXPECT_STREQ(indi.Validate(0.005f), "omega_sd");
  indi.omega_sd_radps = 50.0f;
  indi.tau_cf_s = 0.0f;  // allowed: removes the filter
  EXPECT_EQ(indi.Validate(0.005f), nullptr);
  indi.lambda = 1.0f;
  EXPECT_EQ(indi.Validate(0.005f), nullptr);

  ctrl::VelocityGains vel;
  EXPECT_EQ(vel.Validate(), nullptr);
  vel.k_pd = kNan;
  EXPECT_STREQ(vel.Validate(), "k_pd");

  ctrl::VerticalEstimator::Params ve;
  EXPECT_EQ(ve.Validate(), nullptr);
  ve.dt_s = 0.0f;
  EXPECT_STREQ(ve.Validate(), "dt_s");

  ctrl::MadgwickImu::Params mad;
  EXPECT_TRUE(mad.Validate());
  mad.beta = 10.0f;
  EXPECT_FALSE(mad.Validate());

  // A default ControlModel has no propeller constants: it is not usable.
  EXPECT_STREQ(ctrl::ControlModel{}.Validate(), "k_thrust");
  EXPECT_EQ(S().model.Validate(), nullptr);
  ctrl::ControlModel m = S().model;
  m.g_diag.z = std::numeric_limits<float>::infinity();
  EXPECT_STREQ(m.Validate(), "g_diag");
}

}  // namespace
}  // namespace xvert
