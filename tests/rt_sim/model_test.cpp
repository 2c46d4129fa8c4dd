// Tests of the X-Vert plant (rt_sim/src/model.cpp, trim.cpp, integrator.hpp)
// against the paper (Athayde et al., Robotics 2024): Section 2.1, 3.1-3.3 and
// Appendix A. Every expected number is computed here from the printed
// formulas, independently of the code under test.
#include "xvert/sim/model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <tuple>

#include "xvert/sim/config_io.hpp"
#include "xvert/sim/integrator.hpp"
#include "xvert/sim/trim.hpp"

namespace xvert::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

VehicleParams Vehicle() { return LoadVehicle(std::string(XVERT_SOURCE_DIR) + "/config/xvert.yaml"); }

// The vehicle in a vacuum: no propeller or aerodynamic force at all.
VehicleParams VacuumVehicle() {
  VehicleParams p = Vehicle();
  p.air_density_kgpm3 = 0.0;
  return p;
}

StateVector StillAt(double pd_m, const Quat& q) {
  StateVector x = StateVector::Zero();
  x[StateIndex::kP + 2] = pd_m;
  x.segment<4>(StateIndex::kQ) = q;
  return x;
}

// ---------------------------------------------------------------------------
// Hand evaluation of the printed formulas.
namespace hand {

double KThrust(const VehicleParams& p) {
  return 4.0 / (kPi * kPi) * p.air_density_kgpm3 * std::pow(p.prop_radius_m, 4) * p.ct[0];
}
double KTorque(const VehicleParams& p) {
  return 4.0 / (kPi * kPi * kPi) * p.air_density_kgpm3 * std::pow(p.prop_radius_m, 5) * p.cp[0];
}

// (9)-(11), written as printed (Omega > 0).
void Propeller(const VehicleParams& p, double omega, const Eigen::Vector3d& v_air, double* t, double* q) {
  const double vt = v_air.norm();
  const double cos_phi = vt > 0.0 ? v_air.x() / vt : 1.0;
  const double j = kPi * cos_phi * vt / (omega * p.prop_radius_m);  // (9)
  const double ct = p.ct[2] * j * j + p.ct[1] * j + p.ct[0];
  const double cp = p.cp[2] * j * j + p.cp[1] * j + p.cp[0];
  *t = 4.0 / (kPi * kPi) * p.air_density_kgpm3 * omega * omega * std::pow(p.prop_radius_m, 4) * ct;        // (10)
  *q = 4.0 / (kPi * kPi * kPi) * p.air_density_kgpm3 * omega * omega * std::pow(p.prop_radius_m, 5) * cp;  // (11)
}

// Steady state of (12)-(13) at zero airspeed: the positive root of
// k_Q W^2 + (B_m + K_t K_e / R_m) W - K_t V tau / R_m = 0.
double SteadyOmega(const VehicleParams& p, double tau) {
  const double a = KTorque(p);
  const double b = p.motor_damping_nmspr + p.motor_kt_nmpa * p.motor_ke_vspr / p.motor_resistance_ohm;
  const double c = p.motor_kt_nmpa * p.battery_v * tau / p.motor_resistance_ohm;
  return (-b + std::sqrt(b * b + 4.0 * a * c)) / (2.0 * a);
}

// tau from the steady state of (12)-(13) at speed omega with torque q.
double SteadyThrottle(const VehicleParams& p, double omega, double q) {
  return (p.motor_resistance_ohm * (q + p.motor_damping_nmspr * omega) / p.motor_kt_nmpa + p.motor_ke_vspr * omega) /
         p.battery_v;
}

// (A1)-(A3) exactly as printed.
double CL(const VehicleParams& p, double a, double d) {
  const double dn = d / p.elevon_max_rad;
  return 0.7 * (std::sin(2 * a) + 1.5 * std::sin(2 * a) / (1 + 100 * std::pow(std::sin(a), 4))) +
         (-0.2 * std::sin(std::fabs(a)) + 0.2 * std::pow(std::cos(a), 2)) * dn;
}
double CD(const VehicleParams& p, double a, double d) {
  return 0.1 + 1.1 * std::pow(std::sin(a + p.elevon_chord_m / p.mac_m * d), 2);
}
double Cm(const VehicleParams& p, double a, double d) {
  const double dn = d / p.elevon_max_rad;
  const double s = std::sin((a - kPi) / 2);
  return -0.35 * std::sin(a + 0.2 * dn) -
         0.5 * (std::sin(a) / (1 + 100 * std::pow(s, 4)) +
                dn * (-0.1 * std::sin(a + std::fabs(0.8 * dn)) / (1 + 400 * std::pow(s, 6))));
}

// Hover (3.1) by hand. At V_t = 0, (14) gives V_ind = sqrt(T_ind / (2 rho pi R^2)),
// (15) V_slip = 2 V_ind, (16) r_slip = R / sqrt(2); zone 1 spans 2 r_slip and
// sees alpha_slip = 0, so C_L = C_m = 0 and C_D = 0.1, and zones 2-3 see no
// air. The drag per side is then D = T_ind * 0.1 sqrt(2) c_w / (pi R), a fixed
// fraction kappa of the thrust per rotor T, and (38) 2T - 2D - m g = 0 reads
// 2 k_T Omega0^2 (1 - kappa) = m g.
struct Hover {
  double kappa, omega0, thrust, v_ind, v_slip, r_slip;
};
Hover HoverByHand(const VehicleParams& p, bool total_thrust_in_14) {
  Hover h{};
  const double ratio = total_thrust_in_14 ? 2.0 : 1.0;  // T_ind / T
  h.kappa = ratio * CD(p, 0, 0) * std::sqrt(2.0) * p.mac_m / (kPi * p.prop_radius_m);
  h.omega0 = std::sqrt(p.mass_kg * p.gravity_mps2 / (2.0 * KThrust(p) * (1.0 - h.kappa)));
  h.thrust = KThrust(p) * h.omega0 * h.omega0;
  const double disc = p.air_density_kgpm3 * kPi * p.prop_radius_m * p.prop_radius_m;
  h.v_ind = std::sqrt(ratio * h.thrust / (2.0 * disc));
  h.v_slip = 2.0 * h.v_ind;
  h.r_slip = p.prop_radius_m / std::sqrt(2.0);
  return h;
}

}  // namespace hand

// ---------------------------------------------------------------------------
// Configuration sanity: the values this file relies on are Table A1 / A4.

TEST(VehicleConfig, HoldsTableA1InertiaAndA4ContactPoints) {
  const VehicleParams p = Vehicle();
  Eigen::Matrix3d j;
  j << 3.0e-3, 0, -14e-6, 0, 6.2e-4, 0, -14e-6, 0, 3.5e-3;
  EXPECT_LT((p.inertia_kgm2 - j).norm(), 1e-15);
  const Eigen::Vector3d rc[5] = {{0.117, 0, 0},
                                 {-0.147, 0.25, -0.073},
                                 {-0.147, 0.25, 0.073},
                                 {-0.147, -0.25, 0.073},
                                 {-0.147, -0.25, -0.073}};
  for (int k = 0; k < 5; ++k) EXPECT_LT((p.contact_points_m[static_cast<size_t>(k)] - rc[k]).norm(), 1e-15) << k;
  EXPECT_DOUBLE_EQ(p.air_density_kgpm3, 1.225);
  EXPECT_DOUBLE_EQ(p.gravity_mps2, 9.8065);
}

// ---------------------------------------------------------------------------
// Free fall (2), (4), (29).

TEST(FreeFall, InVacuumIsExactlyParabolicForOneSecond) {
  const VehicleParams p = VacuumVehicle();
  const VehicleModel model(p);
  const double g = p.gravity_mps2;
  StateVector x = StillAt(-1000.0, HoverQuat());
  for (int k = 0; k < 200; ++k) x = Rk4Step(model, x, PlantInput{}, 0.005, 2);
  const double t = 1.0;
  // Nose up: body x points to NED -z, so the fall is along -x body.
  EXPECT_NEAR(x[StateIndex::kV + 0], -g * t, 1e-9);
  EXPECT_NEAR(x[StateIndex::kV + 1], 0.0, 1e-12);
  EXPECT_NEAR(x[StateIndex::kV + 2], 0.0, 1e-9);
  EXPECT_NEAR(x[StateIndex::kP + 2], -1000.0 + 0.5 * g * t * t, 1e-9);  // Down grows
  EXPECT_NEAR(x[StateIndex::kP + 0], 0.0, 1e-9);
  EXPECT_LT(x.segment<3>(StateIndex::kW).norm(), 1e-12);
  EXPECT_LT((x.segment<4>(StateIndex::kQ) - HoverQuat()).norm(), 1e-12);
}

TEST(FreeFall, InAirSpecificForceStartsAtZeroAndFallIsBallisticAtShortTime) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const double g = p.gravity_mps2;
  StateVector x = StillAt(-1000.0, HoverQuat());
  ForceBreakdown fb;
  const StateVector dx = model.Derivative(x, PlantInput{}, &fb);
  EXPECT_LT(fb.specific_force_b.norm(), 1e-12);  // an ideal accelerometer reads 0
  EXPECT_NEAR(dx[StateIndex::kV + 0], -g, 1e-12);
  EXPECT_EQ(fb.contacts, 0);

  for (int k = 0; k < 20; ++k) x = Rk4Step(model, x, PlantInput{}, 0.005, 2);
  // At t = 0.1 s (V_t ~ 1 m/s) the wing drag (C_D(pi) = 0.1 on 0.077 m^2) and
  // the stopped propellers (C_T,2 J^2 term) are each ~5 mN, < 0.05 m/s^2 of
  // the 9.8 m/s^2: by integration that bounds the velocity error by
  // 0.05 * 0.1 / 3 = 1.7e-3 m/s and the drop error by 0.05 * 0.01 / 12 = 4e-5 m.
  const double t = 0.1;
  EXPECT_NEAR(-x[StateIndex::kV + 0], g * t, 2e-3);
  EXPECT_NEAR(x[StateIndex::kP + 2] + 1000.0, 0.5 * g * t * t, 5e-5);
  model.Derivative(x, PlantInput{}, &fb);
  EXPECT_LT(fb.specific_force_b.norm(), 0.05);
}

// ---------------------------------------------------------------------------
// Hover trim (38)-(40) and Omega_max (3.3).

class TrimTest : public ::testing::Test {
 protected:
  TrimTest() : p_(Vehicle()), model_(p_), trim_(SolveHoverTrim(model_)) {}
  VehicleParams p_;
  VehicleModel model_;
  HoverTrim trim_;
};

TEST_F(TrimTest, PaperFiguresWithinAcceptance) {
  EXPECT_NEAR(trim_.omega0_radps, 1167.167, 0.005 * 1167.167);
  EXPECT_NEAR(trim_.tau_t0, 0.831, 0.01 * 0.831);
  EXPECT_NEAR(trim_.omega_max_radps, 1367.665, 0.001 * 1367.665);
}

TEST_F(TrimTest, MatchesClosedFormOfEquation38) {
  const hand::Hover h = hand::HoverByHand(p_, true);
  EXPECT_NEAR(h.kappa, 0.2218, 1e-4);  // D / T per side
  EXPECT_NEAR(trim_.omega0_radps, h.omega0, 1e-6);
  EXPECT_NEAR(trim_.thrust_per_rotor_n, h.thrust, 1e-9);
  EXPECT_NEAR(trim_.drag_per_side_n, h.kappa * h.thrust, 1e-9);
  EXPECT_NEAR(trim_.v_ind0_mps, h.v_ind, 1e-9);
  EXPECT_NEAR(trim_.v_slip0_mps, h.v_slip, 1e-9);
  EXPECT_NEAR(trim_.r_slip0_m, h.r_slip, 1e-12);
  // tau_t0 and Omega_max from the steady state of (12)-(13).
  EXPECT_NEAR(trim_.tau_t0, hand::SteadyThrottle(p_, h.omega0, hand::KTorque(p_) * h.omega0 * h.omega0), 1e-9);
  EXPECT_NEAR(trim_.omega_max_radps, hand::SteadyOmega(p_, 1.0), 1e-6);
}

TEST(Trim, PerRotorInducedVelocityGivesTheReadmeFigure) {
  VehicleParams p = Vehicle();
  p.induced_velocity_thrust = InducedVelocityThrust::kPerRotor;
  const HoverTrim tr = SolveHoverTrim(VehicleModel(p));
  const hand::Hover h = hand::HoverByHand(p, false);
  EXPECT_NEAR(tr.omega0_radps, h.omega0, 1e-6);
  EXPECT_NEAR(tr.omega0_radps, 1092.45, 0.01);  // vehicle_params.hpp
}

TEST_F(TrimTest, HoverIsAnEquilibrium) {
  const StateVector x = HoverState(trim_.omega0_radps);
  const PlantInput u{0.0, 0.0, trim_.tau_t0, trim_.tau_t0};
  ForceBreakdown fb;
  const StateVector dx = model_.Derivative(x, u, &fb);
  const double g = p_.gravity_mps2;
  // Scales: g for v_dot; 1 rad/s^2 for w_dot; for Omega_dot the motor
  // torque K_t I / J_pr ~ 4.9e4 rad/s^2.
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::fabs(dx[StateIndex::kV + i]), 1e-6 * g) << "v_dot " << i;
    EXPECT_LT(std::fabs(dx[StateIndex::kW + i]), 1e-6) << "w_dot " << i;
    EXPECT_LT(std::fabs(dx[StateIndex::kP + i]), 1e-12) << "p_dot " << i;
  }
  EXPECT_LT(dx.segment<4>(StateIndex::kQ).norm(), 1e-12);
  EXPECT_LT(std::fabs(dx[StateIndex::kOmegaR]), 1e-6);
  EXPECT_LT(std::fabs(dx[StateIndex::kOmegaL]), 1e-6);
  EXPECT_EQ(fb.contacts, 0);
  // The accelerometer at hover reads +g along body x (specific force).
  EXPECT_NEAR(fb.specific_force_b.x(), g, 1e-6 * g);
  EXPECT_NEAR(fb.specific_force_b.tail<2>().norm(), 0.0, 1e-9);
}

TEST_F(TrimTest, HoverStaysPutWhenIntegrated) {
  StateVector x = HoverState(trim_.omega0_radps);
  const PlantInput u{0.0, 0.0, trim_.tau_t0, trim_.tau_t0};
  for (int k = 0; k < 400; ++k) x = Rk4Step(model_, x, u, 0.005, 2);  // 2 s
  EXPECT_LT((x.segment<3>(StateIndex::kP) - Eigen::Vector3d(0, 0, -50)).norm(), 1e-6);
  EXPECT_LT(x.segment<3>(StateIndex::kV).norm(), 1e-6);
  EXPECT_NEAR(x[StateIndex::kOmegaR], trim_.omega0_radps, 1e-6);
}

// ---------------------------------------------------------------------------
// Numerical G against (47).

TEST_F(TrimTest, NumericalGHasNegativeDiagonalAndMatchesFormula47InPitch) {
  for (int i = 0; i < 3; ++i) EXPECT_LT(trim_.g_numeric(i, i), 0.0) << i;

  // (47) by hand, with the secant slopes k_{D/L/m} of 3.2 from (A1)-(A3).
  const hand::Hover h = hand::HoverByHand(p_, true);
  const double dmax = p_.elevon_max_rad;
  const double k_l = (hand::CL(p_, 0, dmax) - hand::CL(p_, 0, 0)) / dmax;
  const double k_d = (hand::CD(p_, 0, dmax) - hand::CD(p_, 0, 0)) / dmax;
  const double k_m = (hand::Cm(p_, 0, dmax) - hand::Cm(p_, 0, 0)) / dmax;
  EXPECT_NEAR(k_l, 0.2 / 0.681, 1e-12);  // C_L(0, dmax) = 0.2
  const double c = p_.mac_m;
  const double x_aero = p_.air_density_kgpm3 * h.v_slip * h.v_slip * h.r_slip * c;
  const double w0 = h.omega0;
  const double tau0 = trim_.tau_t0;
  const double dac_y = 0.125, dac_x = -0.0037, dpy = 0.144;
  Eigen::Matrix3d m47;
  m47 << -2 * dac_y * k_l * x_aero, 0, 4 * hand::KTorque(p_) * w0 * w0 / tau0,  //
      0, (2 * c * k_m + 2 * dac_x * k_l) * x_aero, 0,                          //
      2 * dac_y * k_d * x_aero, 0, -4 * dpy * hand::KThrust(p_) * w0 * w0 / tau0;
  const Eigen::Matrix3d g47 = p_.inertia_kgm2.inverse() * m47;
  EXPECT_LT((trim_.g_formula47 - g47).norm(), 1e-6 * g47.norm());
  EXPECT_NEAR(g47(1, 1), -166.56, 0.05);  // our parameters; the paper prints -95.726
  EXPECT_NEAR(trim_.g_numeric(1, 1), g47(1, 1), 0.02 * std::fabs(g47(1, 1)));
  // Roll too is dominated by the linear lift term, so it agrees as well.
  EXPECT_NEAR(trim_.g_numeric(0, 0), g47(0, 0), 0.02 * std::fabs(g47(0, 0)));
}

// ---------------------------------------------------------------------------
// Ground contact (26)-(28).

TEST(GroundContact, RestingOnGroundIsStableWithMotorsOff) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const StateVector x0 = RestingOnGround(p);
  // Nose up, the four wing corners (x = -0.147 m) are lowest and share the
  // weight: static sink g / (4 k_cp) = 24.5 mm.
  EXPECT_NEAR(x0[StateIndex::kP + 2], -0.147 + p.gravity_mps2 / (4 * p.contact_kp_per_s2), 1e-12);
  ForceBreakdown fb;
  model.Derivative(x0, PlantInput{}, &fb);
  EXPECT_EQ(fb.contacts, 4);
  EXPECT_NEAR(fb.f_contact_b.x(), p.mass_kg * p.gravity_mps2, 1e-9);  // carries the weight
  EXPECT_NEAR(fb.specific_force_b.x(), p.gravity_mps2, 1e-9);

  StateVector x = x0;
  for (int k = 0; k < 1000; ++k) x = Rk4Step(model, x, PlantInput{}, 0.005, 2);  // 5 s
  EXPECT_LT((x.segment<3>(StateIndex::kP) - x0.segment<3>(StateIndex::kP)).norm(), 1e-3);
  const Eigen::Vector4d q = x.segment<4>(StateIndex::kQ);
  const double angle = 2.0 * std::asin(std::min(1.0, QuatMultiply(Quat(q[0], -q[1], -q[2], -q[3]), HoverQuat())
                                                         .tail<3>()
                                                         .norm()));
  EXPECT_LT(angle, 0.1 * kDeg);
  EXPECT_LT(x.segment<3>(StateIndex::kV).norm(), 1e-6);
  EXPECT_LT(x.segment<3>(StateIndex::kW).norm(), 1e-6);
}

TEST(GroundContact, HeaveIsTheSpringDamperOfEquation26) {
  // Pressed 5 mm deeper than rest and released: the four corners act as one
  // spring-damper, e'' + 4 k_cv e' + 4 k_cp e = 0, i.e. omega_n = 20 rad/s and
  // zeta = 0.5 with Table A4's k_cp = 100 1/s^2 and k_cv = 5 1/s.
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const StateVector rest = RestingOnGround(p);
  StateVector x = rest;
  const double e0 = 0.005;
  x[StateIndex::kP + 2] += e0;
  const double wn = std::sqrt(4 * p.contact_kp_per_s2), zeta = 4 * p.contact_kv_per_s / (2 * wn);
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  ASSERT_NEAR(wn, 20.0, 1e-12);
  ASSERT_NEAR(zeta, 0.5, 1e-12);
  int k = 0;
  for (double t_check : {0.05, 0.1, 0.2, 0.4}) {
    for (; k * 0.005 < t_check - 1e-9; ++k) x = Rk4Step(model, x, PlantInput{}, 0.005, 2);
    const double t = k * 0.005;
    const double e = e0 * std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t));
    EXPECT_NEAR(x[StateIndex::kP + 2] - rest[StateIndex::kP + 2], e, 2e-6) << "t = " << t;
    EXPECT_LT(x.segment<3>(StateIndex::kW).norm(), 1e-9);  // symmetric: no rotation
  }
}

// ---------------------------------------------------------------------------
// Propeller (9)-(11) and motor (12)-(13).

struct PropCase {
  double omega;
  Eigen::Vector3d v_air;
};

class PropellerTest : public ::testing::TestWithParam<PropCase> {};

TEST_P(PropellerTest, ThrustAndTorqueMatchEquations10And11) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const PropCase c = GetParam();
  double t = 0, q = 0, t_ref = 0, q_ref = 0;
  model.Propeller(c.omega, c.v_air, &t, &q);
  hand::Propeller(p, c.omega, c.v_air, &t_ref, &q_ref);
  EXPECT_NEAR(t, t_ref, 1e-12 * std::fabs(t_ref) + 1e-15);
  EXPECT_NEAR(q, q_ref, 1e-12 * std::fabs(q_ref) + 1e-15);
}

INSTANTIATE_TEST_SUITE_P(
    Points, PropellerTest,
    ::testing::Values(PropCase{1167.167, {0, 0, 0}},        // hover: J = 0
                      PropCase{1200.0, {5.0, 0, 0}},        // axial climb, J = 0.209
                      PropCase{800.0, {3.0, 2.0, -1.0}},    // oblique: only cos(phi) V_t = u counts
                      PropCase{1367.665, {-2.0, 0.5, 0}},   // descending, J < 0
                      PropCase{300.0, {12.0, 0, 0}}));      // windmilling, J = 2.0

TEST(Propeller, HoverValuesByHandAndZeroAdvanceRatio) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  // k_T = 4/pi^2 rho R^4 c_T0 = 1.01657e-6, k_Q = 4/pi^3 rho R^5 c_P0 = 7.8678e-9.
  EXPECT_NEAR(model.k_thrust(), 1.01657e-6, 1e-10);
  EXPECT_NEAR(model.k_torque(), 7.8678e-9, 1e-12);
  double t = 0, q = 0;
  model.Propeller(1000.0, Eigen::Vector3d(0, 3.0, -4.0), &t, &q);  // in-plane flow: J = 0
  EXPECT_NEAR(t, model.k_thrust() * 1e6, 1e-12);
  EXPECT_NEAR(q, model.k_torque() * 1e6, 1e-14);
}

TEST(Motor, AccelerationIsEquation12And13) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const double omega = 1000.0, tau = 0.8, q = 3.0e-3;
  const double current = (p.battery_v * tau - p.motor_ke_vspr * omega) / p.motor_resistance_ohm;  // 8.88 A
  EXPECT_NEAR(current, 8.88, 1e-12);
  const double expected = (p.motor_kt_nmpa * current - q - p.motor_damping_nmspr * omega) / p.rotor_inertia_kgm2;
  EXPECT_NEAR(model.MotorAcceleration(omega, tau, q), expected, 1e-9 * std::fabs(expected));
}

class MotorSteadyStateTest : public ::testing::TestWithParam<double> {};

TEST_P(MotorSteadyStateTest, SettlesAtTheRootOfTheSteadyState) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const double tau = GetParam();
  const double w_ss = hand::SteadyOmega(p, tau);
  EXPECT_NEAR(SteadyOmega(model, tau), w_ss, 1e-6);
  // Integrate the rotor alone from rest: the linearised time constant is
  // J_pr / (K_t K_e / R_m + B_m + 2 k_Q W) ~ 6 ms, so 0.5 s is ~80 of them.
  const VehicleModel vacuum(VacuumVehicle());
  StateVector x = HoverState(0.0);
  const PlantInput u{0, 0, tau, tau};
  for (int k = 0; k < 100; ++k) x = Rk4Step(vacuum, x, u, 0.005, 4);
  // In vacuum Q = 0, so the steady state solves K_t (V tau - K_e W) / R_m = B_m W.
  const double w_vac = p.motor_kt_nmpa * p.battery_v * tau / p.motor_resistance_ohm /
                       (p.motor_damping_nmspr + p.motor_kt_nmpa * p.motor_ke_vspr / p.motor_resistance_ohm);
  EXPECT_NEAR(x[StateIndex::kOmegaR], w_vac, 1e-6 * w_vac);
}

INSTANTIATE_TEST_SUITE_P(Throttles, MotorSteadyStateTest, ::testing::Values(0.2, 0.5, 0.831, 1.0));

// ---------------------------------------------------------------------------
// Induced velocity (14).

struct InducedCase {
  double thrust_n, airspeed_mps, cos_phi;
};

class InducedVelocityTest : public ::testing::TestWithParam<InducedCase> {};

TEST_P(InducedVelocityTest, SolvesTheQuarticOnItsPhysicalBranch) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const InducedCase c = GetParam();
  const double v = model.InducedVelocity(c.thrust_n, c.airspeed_mps, c.cos_phi);
  const double rhs = c.thrust_n / (2 * p.air_density_kgpm3 * kPi * p.prop_radius_m * p.prop_radius_m);
  const double a = c.cos_phi * c.airspeed_mps, b = c.airspeed_mps * c.airspeed_mps;
  auto h = [&](double s) { return s * s * s * s + 2 * a * s * s * s + b * s * s - rhs * rhs; };
  ASSERT_GT(v, 0.0);
  EXPECT_NEAR(h(v), 0.0, 1e-9 * rhs * rhs);
  // The largest root: the quartic stays positive beyond it.
  for (double s = v * 1.001; s < v + 50.0; s += 0.25) EXPECT_GT(h(s), 0.0) << s;
  if (c.airspeed_mps == 0.0) {
    EXPECT_NEAR(v, std::sqrt(rhs), 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(Points, InducedVelocityTest,
                         ::testing::Values(InducedCase{2.7724, 0.0, 1.0}, InducedCase{0.5, 0.0, 0.3},
                                           InducedCase{2.7724, 3.0, 1.0}, InducedCase{2.7724, 10.0, 1.0},
                                           InducedCase{1.0, 5.0, 0.0}, InducedCase{1.0, 5.0, 0.5},
                                           InducedCase{2.0, 2.0, -0.5}, InducedCase{2.0, 1.0, -1.0},
                                           InducedCase{0.2, 15.0, 0.8}));

TEST(InducedVelocity, NoThrustNoInducedVelocity) {
  const VehicleModel model(Vehicle());
  EXPECT_EQ(model.InducedVelocity(0.0, 3.0, 1.0), 0.0);
  EXPECT_EQ(model.InducedVelocity(-1.0, 3.0, 1.0), 0.0);
}

TEST(InducedVelocity, DerivativeUsesItWithTheConfiguredThrust) {
  VehicleParams p = Vehicle();
  const double w = 1100.0;
  ForceBreakdown fb;
  const double disc = p.air_density_kgpm3 * kPi * p.prop_radius_m * p.prop_radius_m;
  VehicleModel(p).Derivative(HoverState(w), PlantInput{}, &fb);
  const double t = hand::KThrust(p) * w * w;
  EXPECT_NEAR(fb.thrust_n[0], t, 1e-12);
  EXPECT_NEAR(fb.v_ind_mps[0], std::sqrt(2 * t / (2 * disc)), 1e-9);  // total thrust
  EXPECT_NEAR(fb.r_slip_m[0], p.prop_radius_m / std::sqrt(2.0), 1e-12);  // (16) at V_t = 0
  p.induced_velocity_thrust = InducedVelocityThrust::kPerRotor;
  VehicleModel(p).Derivative(HoverState(w), PlantInput{}, &fb);
  EXPECT_NEAR(fb.v_ind_mps[1], std::sqrt(t / (2 * disc)), 1e-9);
}

// ---------------------------------------------------------------------------
// Aerodynamic curves (A1)-(A3).

class AeroCurveTest : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(AeroCurveTest, MatchesThePrintedFormulas) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const auto [alpha, delta] = GetParam();
  EXPECT_NEAR(model.CL(alpha, delta), hand::CL(p, alpha, delta), 1e-12);
  EXPECT_NEAR(model.CD(alpha, delta), hand::CD(p, alpha, delta), 1e-12);
  EXPECT_NEAR(model.Cm(alpha, delta), hand::Cm(p, alpha, delta), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Grid, AeroCurveTest,
                         ::testing::Combine(::testing::Values(-3.0, -1.9, -0.6, -0.1, 0.0, 0.15, 0.5, 1.2, 1.5708,
                                                              2.4, 3.1),
                                            ::testing::Values(-0.681, -0.3, 0.0, 0.12, 0.681)));

TEST(AeroCurves, HandValuesAtZeroAngleOfAttack) {
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  EXPECT_DOUBLE_EQ(model.CL(0, 0), 0.0);
  EXPECT_NEAR(model.CD(0, 0), 0.1, 1e-15);
  EXPECT_NEAR(model.CL(0, 0.681), 0.2, 1e-15);
  // C_m(0, dmax) = -0.35 sin(0.2) + 0.05 sin(0.8) / 401.
  EXPECT_NEAR(model.Cm(0, 0.681), -0.35 * std::sin(0.2) + 0.05 * std::sin(0.8) / 401.0, 1e-15);
}

// ---------------------------------------------------------------------------
// Wing (19)-(23) and the lateral and rate derivatives (24)-(25).

TEST(Wing, SlipstreamZoneAtHoverIsEquations21To23) {
  // V_t = 0: only zone 1 (span 2 r_slip = sqrt(2) R) sees air, at
  // alpha_slip = 0 and V_slip = 2 V_ind; the wind axes are the body axes.
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const hand::Hover h = hand::HoverByHand(p, true);
  const StateVector x = HoverState(h.omega0);
  const double dr = 0.3, dl = -0.1;
  ForceBreakdown fb;
  model.Derivative(x, PlantInput{dr, dl, 0.8, 0.8}, &fb);
  const double q1 = 0.5 * p.air_density_kgpm3 * h.v_slip * h.v_slip, c = p.mac_m, b1 = 2 * h.r_slip;
  Eigen::Vector3d f = Eigen::Vector3d::Zero(), m = Eigen::Vector3d::Zero();
  for (int side = 0; side < 2; ++side) {
    const double d = side == 0 ? dr : dl;
    const Eigen::Vector3d ac = side == 0 ? p.ac_right_m : p.ac_left_m;
    const Eigen::Vector3d fs(-q1 * c * b1 * hand::CD(p, 0, d), 0.0, -q1 * c * b1 * hand::CL(p, 0, d));  // (19), (21)-(22)
    f += fs;
    m += Eigen::Vector3d(0, q1 * c * c * b1 * hand::Cm(p, 0, d), 0) + ac.cross(fs);  // (20), (23)
  }
  EXPECT_LT((fb.f_aero_b - f).norm(), 1e-12) << fb.f_aero_b.transpose() << " vs " << f.transpose();
  EXPECT_LT((fb.m_aero_b - m).norm(), 1e-12) << fb.m_aero_b.transpose() << " vs " << m.transpose();
  // The elevons' lift pitches the nose: differential deflection also rolls.
  EXPECT_GT(std::fabs(m.x()), 1e-3);
}

TEST(Wing, FreeStreamZonesInForwardFlight) {
  // Rotors stopped (no induced velocity): every zone sees V_t and alpha;
  // zones 1-2 (elevon span b_e = 0.19 m) the deflection, zone 3 (the rest of
  // the half wing, b_w / 2 - b_e = 0.06 m; the printed b_w / 3 - b_e < 0)
  // none. Forces along -x_w (drag) and -z_w (lift).
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  StateVector x = StillAt(-100.0, HoverQuat());
  const double u = 8.0, w = 1.2, alpha = std::atan2(w, u), vt = std::hypot(u, w);
  x[StateIndex::kV + 0] = u;
  x[StateIndex::kV + 2] = w;
  const double dr = 0.25, dl = -0.4;
  ForceBreakdown fb;
  model.Derivative(x, PlantInput{dr, dl, 0, 0}, &fb);
  ASSERT_EQ(fb.v_ind_mps[0], 0.0);
  const double qbar = 0.5 * p.air_density_kgpm3 * vt * vt, c = p.mac_m;
  const double b_el = p.elevon_span_m, b3 = 0.5 * p.wingspan_m - p.elevon_span_m;
  const Eigen::Vector3d xw(std::cos(alpha), 0, std::sin(alpha)), zw(-std::sin(alpha), 0, std::cos(alpha));
  Eigen::Vector3d f = Eigen::Vector3d::Zero(), m = Eigen::Vector3d::Zero();
  for (int side = 0; side < 2; ++side) {
    const double d = side == 0 ? dr : dl;
    const Eigen::Vector3d ac = side == 0 ? p.ac_right_m : p.ac_left_m;
    const double drag = qbar * c * (b_el * hand::CD(p, alpha, d) + b3 * hand::CD(p, alpha, 0));
    const double lift = qbar * c * (b_el * hand::CL(p, alpha, d) + b3 * hand::CL(p, alpha, 0));
    const Eigen::Vector3d fs = -drag * xw - lift * zw;
    f += fs;
    m += Eigen::Vector3d(0, qbar * c * c * (b_el * hand::Cm(p, alpha, d) + b3 * hand::Cm(p, alpha, 0)), 0) +
         ac.cross(fs);
  }
  EXPECT_LT((fb.f_aero_b - f).norm(), 1e-10 * f.norm()) << fb.f_aero_b.transpose() << " vs " << f.transpose();
  EXPECT_LT((fb.m_aero_b - m).norm(), 1e-10 * m.norm()) << fb.m_aero_b.transpose() << " vs " << m.transpose();
}

struct RateCase {
  const char* name;
  Eigen::Vector3d w;
};

class RateDerivativeTest : public ::testing::TestWithParam<RateCase> {};

TEST_P(RateDerivativeTest, AddsTheTermsOf24And25) {
  // Same airspeed with and without the rate: the difference is the rate part
  // of (24)-(25), 1/2 rho V^2 b c * b / (2 V) (...) = rho V b c / 4 * b (...).
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  StateVector x = StillAt(-100.0, HoverQuat());
  const double vt = 6.0;
  x[StateIndex::kV + 0] = vt;  // alpha = beta = 0: wind axes = body axes
  ForceBreakdown still, turning;
  model.Derivative(x, PlantInput{}, &still);
  x.segment<3>(StateIndex::kW) = GetParam().w;
  model.Derivative(x, PlantInput{}, &turning);
  const double k = 0.25 * p.air_density_kgpm3 * vt * p.wingspan_m * p.mac_m, b = p.wingspan_m, c = p.mac_m;
  const double pr = GetParam().w.x(), qr = GetParam().w.y(), rr = GetParam().w.z();
  // Lift from the pitch rate acts along -z_w, like all lift here (the paper
  // prints +z_w).
  const Eigen::Vector3d df(0, k * b * (p.c_y_p * pr + p.c_y_r * rr), -k * c * p.c_l_q * qr);
  const Eigen::Vector3d dm(k * b * b * (p.c_roll_p * pr + p.c_roll_r * rr), k * c * c * p.c_m_q * qr,
                           k * b * b * (p.c_n_p * pr + p.c_n_r * rr));
  EXPECT_LT((turning.f_aero_b - still.f_aero_b - df).norm(), 1e-12);
  EXPECT_LT((turning.m_aero_b - still.m_aero_b - dm).norm(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Rates, RateDerivativeTest,
                         ::testing::Values(RateCase{"Roll", {0.8, 0, 0}}, RateCase{"Pitch", {0, -1.1, 0}},
                                           RateCase{"Yaw", {0, 0, 0.6}}, RateCase{"All", {0.3, 0.5, -0.7}}),
                         [](const auto& tp) { return std::string(tp.param.name); });

TEST(LateralDerivatives, SideslipTermsOf24And25) {
  // V along (cos b, sin b, 0): alpha = 0, so the zones give drag only, along
  // -x_w (C_D = 0.1, C_L = C_m = 0), and (24)-(25) add
  // 1/2 rho V^2 b c [C_Ybeta sin b] along y_w and b [C_lbeta sin b, 0, C_nbeta sin 2b].
  const VehicleParams p = Vehicle();
  const VehicleModel model(p);
  const double vt = 7.0, beta = 10 * kDeg;
  StateVector x = StillAt(-100.0, HoverQuat());
  x[StateIndex::kV + 0] = vt * std::cos(beta);
  x[StateIndex::kV + 1] = vt * std::sin(beta);
  ForceBreakdown fb;
  model.Derivative(x, PlantInput{}, &fb);
  const double qbar = 0.5 * p.air_density_kgpm3 * vt * vt, b = p.wingspan_m, c = p.mac_m;
  const Eigen::Vector3d xw(std::cos(beta), std::sin(beta), 0), yw(-std::sin(beta), std::cos(beta), 0);
  const double drag_side = qbar * c * 0.5 * b * 0.1;  // each half wing, all three zones
  Eigen::Vector3d f = qbar * b * c * p.c_y_beta * std::sin(beta) * yw;
  Eigen::Vector3d m(qbar * b * c * b * p.c_roll_beta * std::sin(beta), 0,
                    qbar * b * c * b * p.c_n_beta * std::sin(2 * beta));
  for (const Eigen::Vector3d& ac : {p.ac_right_m, p.ac_left_m}) {
    f += -drag_side * xw;
    m += ac.cross(-drag_side * xw);
  }
  EXPECT_LT((fb.f_aero_b - f).norm(), 1e-12) << fb.f_aero_b.transpose() << " vs " << f.transpose();
  EXPECT_LT((fb.m_aero_b - m).norm(), 1e-12) << fb.m_aero_b.transpose() << " vs " << m.transpose();
}

// ---------------------------------------------------------------------------
// Attitude kinematics and the integrator.

Eigen::Vector3d AngularMomentumNed(const VehicleParams& p, const StateVector& x) {
  return BodyToNed(x.segment<4>(StateIndex::kQ)) * (p.inertia_kgm2 * x.segment<3>(StateIndex::kW));
}

StateVector TumblingState(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-8.0, 8.0);
  StateVector x = StillAt(-1.0e4, HoverQuat());
  x.segment<3>(StateIndex::kW) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  Eigen::Vector4d q(u(rng), u(rng), u(rng), u(rng));
  x.segment<4>(StateIndex::kQ) = q.normalized();
  return x;
}

TEST(Kinematics, QuaternionDerivativeIsTangentToTheUnitSphere) {
  const VehicleModel model(Vehicle());
  std::mt19937_64 rng(7);
  for (int i = 0; i < 20; ++i) {
    const StateVector x = TumblingState(rng);
    const StateVector dx = model.Derivative(x, PlantInput{});
    EXPECT_NEAR(x.segment<4>(StateIndex::kQ).dot(dx.segment<4>(StateIndex::kQ)), 0.0, 1e-12);
    // (4): q_dot = 1/2 q (x) [0, w], body rates on the right.
    const Eigen::Vector3d w = x.segment<3>(StateIndex::kW);
    const Quat expected = 0.5 * QuatMultiply(x.segment<4>(StateIndex::kQ), Quat(0, w.x(), w.y(), w.z()));
    EXPECT_LT((dx.segment<4>(StateIndex::kQ) - expected).norm(), 1e-12);
  }
}

TEST(Integrator, TorqueFreeTumblingKeepsUnitQuaternionMomentumAndEnergy) {
  const VehicleParams p = VacuumVehicle();
  const VehicleModel model(p);
  std::mt19937_64 rng(42);
  for (int run = 0; run < 3; ++run) {
    StateVector x = TumblingState(rng);
    const Eigen::Vector3d h0 = AngularMomentumNed(p, x);
    const Eigen::Vector3d w0 = x.segment<3>(StateIndex::kW);
    const double e0 = 0.5 * w0.dot(p.inertia_kgm2 * w0);
    for (int k = 0; k < 2000; ++k) {  // 10 s
      x = Rk4Step(model, x, PlantInput{}, 0.005, 1);
      ASSERT_NEAR(x.segment<4>(StateIndex::kQ).norm(), 1.0, 1e-12);
    }
    const Eigen::Vector3d w = x.segment<3>(StateIndex::kW);
    EXPECT_LT((AngularMomentumNed(p, x) - h0).norm(), 1e-7 * h0.norm()) << run;
    EXPECT_NEAR(0.5 * w.dot(p.inertia_kgm2 * w), e0, 1e-7 * e0) << run;
    EXPECT_GT((w - w0).norm(), 0.1) << "the body really tumbles";
  }
}

TEST(Integrator, Rk4IsFourthOrder) {
  const VehicleParams p = VacuumVehicle();
  const VehicleModel model(p);
  std::mt19937_64 rng(3);
  const StateVector x0 = TumblingState(rng);
  auto run = [&](int substeps) {
    StateVector x = x0;
    for (int k = 0; k < 100; ++k) x = Rk4Step(model, x, PlantInput{}, 0.02, substeps);  // 2 s
    return x;
  };
  const StateVector ref = run(64);
  const double e1 = (run(1) - ref).segment<7>(StateIndex::kW).norm();
  const double e2 = (run(2) - ref).segment<7>(StateIndex::kW).norm();
  ASSERT_GT(e1, 1e-10);
  EXPECT_GT(e1 / e2, 12.0);  // 2^4 = 16 for a fourth-order method
  EXPECT_LT(e1 / e2, 20.0);
}

}  // namespace
}  // namespace xvert::sim
