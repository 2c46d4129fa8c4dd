// The X-Vert nonlinear model, paper 2.1 and Appendix A: rigid body with a
// quaternion attitude (2)-(4), propulsion (7)-(16), the three-zone wing per
// side (17)-(23) with the aerodynamic curves (A1)-(A3), lateral and rate
// derivatives (24)-(25), five-point ground contact (26)-(28) and gravity (29).
//
// Pure: no clocks, threads, I/O or allocation. Derivative() is the right-
// hand side x_dot = f(x, u); the integrator lives in integrator.hpp.
#pragma once

#include <Eigen/Dense>

#include "xvert/sim/frames.hpp"
#include "xvert/sim/vehicle_params.hpp"

namespace xvert::sim {

// x = [v_g^B (3), w_g^B (3), p^NED (3), q^NED (4), Omega_R, Omega_L].
using StateVector = Eigen::Matrix<double, 15, 1>;

struct StateIndex {
  static constexpr int kV = 0;
  static constexpr int kW = 3;
  static constexpr int kP = 6;
  static constexpr int kQ = 9;
  static constexpr int kOmegaR = 13;
  static constexpr int kOmegaL = 14;
};

// The side inputs as the servos and ESCs receive them.
struct PlantInput {
  double delta_right_rad = 0.0;
  double delta_left_rad = 0.0;
  double tau_right = 0.0;  // [0, 1]
  double tau_left = 0.0;   // [0, 1]
};

// The elevon-dependent factors of the curves (A1)-(A3) for one deflection:
// computed once per input rather than in every evaluation of the model.
struct ElevonTerms {
  double dn = 0.0;              // delta / delta_max
  double s02 = 0.0, c02 = 1.0;  // sin, cos of 0.2 dn              (A3)
  double sf = 0.0, cf = 1.0;    // sin, cos of (c_f / c_w) delta     (A2)
  double s08 = 0.0, c08 = 1.0;  // sin, cos of |0.8 dn|              (A3)
};

// An input clamped to the actuator limits, with its elevon terms.
struct PreparedInput {
  PlantInput u;
  ElevonTerms right, left, none;
  // The air's velocity, NED [m/s], held with the input (wind.hpp); zero is
  // still air, the paper's assumption (2.1.1).
  Eigen::Vector3d wind_ned = Eigen::Vector3d::Zero();
};

// Everything Derivative() computes on the way, for sensors, tests and logs.
struct ForceBreakdown {
  Eigen::Vector3d f_prop_b = Eigen::Vector3d::Zero(), m_prop_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_aero_b = Eigen::Vector3d::Zero(), m_aero_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_contact_b = Eigen::Vector3d::Zero(), m_contact_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_grav_b = Eigen::Vector3d::Zero();
  double thrust_n[2] = {0.0, 0.0};  // [R, L]
  double torque_nm[2] = {0.0, 0.0};
  double v_ind_mps[2] = {0.0, 0.0};
  double r_slip_m[2] = {0.0, 0.0};
  int contacts = 0;                  // points below the ground
  // Height of the lowest contact point above the ground; far from the ground
  // (CG higher than the farthest point's reach) a lower bound of it.
  double lowest_point_height_m = 0;
  // Specific force (what an ideal accelerometer at the CG reads):
  // (f - f_gravity) / m, body axes.
  Eigen::Vector3d specific_force_b = Eigen::Vector3d::Zero();
  // The velocity relative to the air, v_a = v_g - v_w, body axes.
  Eigen::Vector3d v_air_b = Eigen::Vector3d::Zero();
};

class VehicleModel {
 public:
  explicit VehicleModel(const VehicleParams& p);

  PreparedInput Prepare(const PlantInput& u) const;
  StateVector Derivative(const StateVector& x, const PreparedInput& u, ForceBreakdown* out = nullptr) const;
  StateVector Derivative(const StateVector& x, const PlantInput& u, ForceBreakdown* out = nullptr) const {
    return Derivative(x, Prepare(u), out);
  }

  // Propeller (9)-(11) for one rotor: thrust and torque at speed omega with
  // the air velocity v_a^B.
  void Propeller(double omega_radps, const Eigen::Vector3d& v_air_b, double* thrust_n, double* torque_nm) const;
  // Induced velocity, positive root of the quartic (14).
  double InducedVelocity(double thrust_n, double airspeed_mps, double cos_phi) const;
  // Motor (12)-(13): d Omega / dt.
  double MotorAcceleration(double omega_radps, double tau, double torque_nm) const;

  // Aerodynamic curves (A1)-(A3).
  double CL(double alpha_rad, double delta_rad) const;
  double CD(double alpha_rad, double delta_rad) const;
  double Cm(double alpha_rad, double delta_rad) const;

  const VehicleParams& params() const { return p_; }
  const Eigen::Matrix3d& inertia_inv() const { return j_inv_; }
  double k_thrust() const { return k_thrust_; }  // 4/pi^2 rho R^4 C_T(0)
  double k_torque() const { return k_torque_; }  // 4/pi^3 rho R^5 C_P(0)

 private:
  void Aerodynamics(const Eigen::Vector3d& v_air_b, const Eigen::Vector3d& w_b, const PreparedInput& u,
                    const double v_ind[2], const double r_slip[2], Eigen::Vector3d* f, Eigen::Vector3d* m) const;
  void GroundContact(const StateVector& x, const Eigen::Matrix3d& r_bn, Eigen::Vector3d* f, Eigen::Vector3d* m,
                     int* contacts, double* lowest) const;

  VehicleParams p_;
  Eigen::Matrix3d j_inv_;
  double thrust_scale_;  // 4/pi^2 rho R^4
  double torque_scale_;  // 4/pi^3 rho R^5
  double k_thrust_;
  double k_torque_;
  double contact_reach_m_;  // largest distance of a contact point from the CG
  double sin_incidence_, cos_incidence_;  // of the wing incidence i_w
  ElevonTerms none_;  // the terms of a centred elevon (zone 3), once
};

// Wind-to-body rotation R_W^B for angle of attack alpha and sideslip beta.
Eigen::Matrix3d WindToBody(double alpha_rad, double beta_rad);

}  // namespace xvert::sim
