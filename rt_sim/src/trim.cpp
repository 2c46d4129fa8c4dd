#include "xvert/sim/trim.hpp"

#include <cmath>

namespace xvert::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

template <typename F>
double Bisect(F f, double lo, double hi) {
  double flo = f(lo);
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double fm = f(mid);
    if ((fm < 0.0) == (flo < 0.0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
    if (hi - lo < 1e-12 * (1.0 + std::fabs(mid))) break;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

StateVector HoverState(double omega_radps) {
  StateVector x = StateVector::Zero();
  x.segment<3>(StateIndex::kP) = Eigen::Vector3d(0.0, 0.0, -50.0);
  x.segment<4>(StateIndex::kQ) = HoverQuat();
  x[StateIndex::kOmegaR] = omega_radps;
  x[StateIndex::kOmegaL] = omega_radps;
  return x;
}

double SteadyOmega(const VehicleModel& model, double tau) {
  const Eigen::Vector3d still = Eigen::Vector3d::Zero();
  return Bisect(
      [&](double w) {
        double t, q;
        model.Propeller(w, still, &t, &q);
        return model.MotorAcceleration(w, tau, q);
      },
      0.0, 10000.0);
}

HoverTrim SolveHoverTrim(const VehicleModel& model) {
  const VehicleParams& p = model.params();
  HoverTrim tr;
  const PlantInput neutral{};

  // (38): 2 T(Omega) - 2 D(alpha_w, delta_e = 0) - m g0 = 0, evaluated with
  // the model's own forces along body x, so the trim is an equilibrium of the
  // model by construction.
  auto net_force_x = [&](double w) {
    ForceBreakdown fb;
    model.Derivative(HoverState(w), neutral, &fb);
    return fb.f_prop_b.x() + fb.f_aero_b.x() + fb.f_grav_b.x();
  };
  tr.omega0_radps = Bisect(net_force_x, 1.0, 5000.0);

  ForceBreakdown fb;
  model.Derivative(HoverState(tr.omega0_radps), neutral, &fb);
  tr.thrust_per_rotor_n = fb.thrust_n[0];
  tr.drag_per_side_n = -0.5 * fb.f_aero_b.x();
  tr.v_ind0_mps = fb.v_ind_mps[0];
  tr.v_slip0_mps = 2.0 * fb.v_ind_mps[0];
  tr.r_slip0_m = fb.r_slip_m[0];

  // tau_t,0: steady state of (12)-(13) at Omega_0.
  const double w0 = tr.omega0_radps;
  const double q0 = fb.torque_nm[0];
  tr.tau_t0 = (p.motor_resistance_ohm * (q0 + p.motor_damping_nmspr * w0) / p.motor_kt_nmpa + p.motor_ke_vspr * w0) /
              p.battery_v;
  tr.omega_max_radps = SteadyOmega(model, 1.0);

  // Numerical G: central differences of wdot at hover. For tau_r the rotors
  // are put at the speeds they settle at for tau_t0 +- eps, the static
  // counterpart of the paper's Omega ~ (Omega_0 / tau_t0) tau in (44).
  const double eps = 1e-4;
  for (int j = 0; j < 3; ++j) {
    Eigen::Vector3d wdot[2];
    for (int s = 0; s < 2; ++s) {
      const double e = s == 0 ? eps : -eps;
      PlantInput u{0.0, 0.0, tr.tau_t0, tr.tau_t0};
      StateVector x = HoverState(w0);
      if (j == 0) {
        u.delta_right_rad = e;
        u.delta_left_rad = -e;
      } else if (j == 1) {
        u.delta_right_rad = e;
        u.delta_left_rad = e;
      } else {
        u.tau_right = tr.tau_t0 + e;
        u.tau_left = tr.tau_t0 - e;
        x[StateIndex::kOmegaR] = SteadyOmega(model, u.tau_right);
        x[StateIndex::kOmegaL] = SteadyOmega(model, u.tau_left);
      }
      wdot[s] = model.Derivative(x, u).segment<3>(StateIndex::kW);
    }
    tr.g_numeric.col(j) = (wdot[0] - wdot[1]) / (2.0 * eps);
  }

  // (45)-(47) with the secant slopes k_{D/L/m} of 3.2.
  const double dmax = p.elevon_max_rad;
  const double k_l = (model.CL(0.0, dmax) - model.CL(0.0, 0.0)) / dmax;
  const double k_d = (model.CD(0.0, dmax) - model.CD(0.0, 0.0)) / dmax;
  const double k_m = (model.Cm(0.0, dmax) - model.Cm(0.0, 0.0)) / dmax;
  const double c = p.mac_m;
  const double x_aero = p.air_density_kgpm3 * tr.v_slip0_mps * tr.v_slip0_mps * tr.r_slip0_m * c;
  const double kt = model.k_thrust(), kq = model.k_torque();
  const double dac_y = p.ac_right_m.y(), dac_x = p.ac_right_m.x(), dpy = p.prop_pos_right_m.y();
  Eigen::Matrix3d m47;
  m47 << -2.0 * dac_y * k_l * x_aero, 0.0, 4.0 * kq * w0 * w0 / tr.tau_t0,
      0.0, (2.0 * c * k_m + 2.0 * dac_x * k_l) * x_aero, 0.0,
      2.0 * dac_y * k_d * x_aero, 0.0, -4.0 * dpy * kt * w0 * w0 / tr.tau_t0;
  tr.g_formula47 = model.inertia_inv() * m47;

  // (53): inverting it, each side's elevon moment per radian is
  // c_{x|y} T_i / (pi R^2) (the roll demand is shared by both elevons, the
  // factor 2 of R^2 pi / (2 k_T) included); with our slipstream it is
  // qbar_slip c_w b_z1 times d_AC,y k_L (roll) or -(c_w k_m + d_AC,x k_L)
  // (pitch) at hover.
  const double qbar1 = 0.5 * p.air_density_kgpm3 * tr.v_slip0_mps * tr.v_slip0_mps;
  const double b1 = 2.0 * tr.r_slip0_m;
  const double per_thrust = kPi * p.prop_radius_m * p.prop_radius_m / tr.thrust_per_rotor_n;
  tr.bnc_cx_m2 = dac_y * k_l * qbar1 * c * b1 * per_thrust;
  tr.bnc_cy_m2 = -(c * k_m + dac_x * k_l) * qbar1 * c * b1 * per_thrust;
  return tr;
}

ctrl::ControlModel MakeControlModel(const VehicleParams& p, const HoverTrim& trim, const Eigen::Vector3d& g_diag) {
  ctrl::ControlModel m;
  auto f = [](double v) { return static_cast<float>(v); };
  const VehicleModel model(p);
  m.mass_kg = f(p.mass_kg);
  m.g0_mps2 = f(p.gravity_mps2);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.inertia_kgm2.m[i][j] = f(p.inertia_kgm2(i, j));
  m.k_thrust = f(model.k_thrust());
  m.k_torque = f(model.k_torque());
  m.air_density_kgpm3 = f(p.air_density_kgpm3);
  m.prop_radius_m = f(p.prop_radius_m);
  m.prop_arm_y_m = f(p.prop_pos_right_m.y());
  m.battery_v = f(p.battery_v);
  m.motor_resistance_ohm = f(p.motor_resistance_ohm);
  m.motor_ke_vspr = f(p.motor_ke_vspr);
  m.motor_kt_nmpa = f(p.motor_kt_nmpa);
  m.motor_damping_nmspr = f(p.motor_damping_nmspr);
  m.omega_max_radps = f(trim.omega_max_radps);
  m.elevon_max_rad = f(p.elevon_max_rad);
  m.bnc_cx_m2 = f(trim.bnc_cx_m2);
  m.bnc_cy_m2 = f(trim.bnc_cy_m2);
  m.g_diag = {f(g_diag.x()), f(g_diag.y()), f(g_diag.z())};
  m.Finalise();
  return m;
}

StateVector RestingOnGround(const VehicleParams& p) {
  StateVector x = StateVector::Zero();
  const Quat q = HoverQuat();
  x.segment<4>(StateIndex::kQ) = q;
  const Eigen::Matrix3d r = BodyToNed(q);
  // Lowest points and how many share that level; the static sink shares the
  // weight between them: n m k_p d = m g.
  double lowest = -1e300;
  for (const auto& rc : p.contact_points_m) lowest = std::max(lowest, r.row(2).dot(rc));
  int n = 0;
  for (const auto& rc : p.contact_points_m)
    if (r.row(2).dot(rc) > lowest - 1e-9) ++n;
  const double sink = p.gravity_mps2 / (n * p.contact_kp_per_s2);
  x[StateIndex::kP + 2] = -lowest + sink;
  return x;
}

HoverTrim DispersedHoverTrim(const DispersionSet& set, const PlantSample& s, const VehicleParams& vehicle,
                             const SensorParams& sensors, const WindParams& wind) {
  VehicleParams v = vehicle;
  SensorParams sn = sensors;
  WindParams w = wind;
  ApplyPlantSample(set, s, &v, &sn, &w);
  return SolveHoverTrim(VehicleModel(v));
}

std::vector<PlantSample> PlantsThatHover(const DispersionSet& set, const std::vector<PlantSample>& plants,
                                         const VehicleParams& vehicle, const SensorParams& sensors,
                                         const WindParams& wind, double max_tau_t0, std::vector<int>* set_aside) {
  std::vector<PlantSample> kept;
  for (const PlantSample& s : plants) {
    if (DispersedHoverTrim(set, s, vehicle, sensors, wind).tau_t0 <= max_tau_t0) {
      kept.push_back(s);
    } else if (set_aside) {
      set_aside->push_back(s.index);
    }
  }
  return kept;
}

}  // namespace xvert::sim
