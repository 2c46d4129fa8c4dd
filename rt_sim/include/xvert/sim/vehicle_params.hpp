// Parameters of the X-Vert model: paper Appendix A (Tables A1-A5), read from
// config/xvert.yaml (never hard-coded: see config_io.hpp). SI units; vectors
// in body axes (x out of the nose, y right wing, z belly), NED inertial.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Dense>

namespace xvert::sim {

// How the thrust in the induced-velocity quartic (14) is read. The paper
// writes "T" without a side subscript; solving (38) with the total thrust of
// both proprotors reproduces its Omega_0 = 1167.167 rad/s (we get 1167.71),
// while per-rotor momentum theory gives 1092.45 rad/s (rt_sim/README.md,
// "Trim and G").
enum class InducedVelocityThrust : std::uint8_t { kTotal, kPerRotor };

struct VehicleParams {
  // Table A1: geometry and mass.
  double wingspan_m = 0.500;            // b_w
  double mac_m = 0.154;                 // c_w
  double wing_area_m2 = 0.077;          // S_w
  double mass_kg = 0.220;               // m_uav
  Eigen::Matrix3d inertia_kgm2 = Eigen::Matrix3d::Identity();  // J_uav
  double elevon_chord_m = 0.062;        // c_f
  double elevon_span_m = 0.190;         // b_f (b_e in 2.1.3)
  double elevon_max_rad = 0.681;        // delta_max

  // Table A2: propulsion.
  Eigen::Vector3d prop_pos_right_m{0.037, 0.144, 0.0};  // d_pr,R
  Eigen::Vector3d prop_pos_left_m{0.037, -0.144, 0.0};  // d_pr,L
  double prop_radius_m = 0.0625;                        // R_prop
  std::array<double, 3> ct{0.1342, -0.1196, -0.1281};   // c_T,0, c_T,1, c_T,2
  std::array<double, 3> cp{0.0522, -0.0146, -0.0602};   // c_P,0, c_P,1, c_P,2
  double battery_v = 7.4;                               // V_bat
  double motor_resistance_ohm = 0.25;                   // R_m
  double motor_ke_vspr = 3.7e-3;                        // K_e [V s/rad]
  double rotor_inertia_kgm2 = 4.2e-7;                   // J_pr
  double motor_kt_nmpa = 2.8e-3;                        // K_t [N m/A]
  double motor_damping_nmspr = 8.4e-6;                  // B_m [N m s/rad]
  InducedVelocityThrust induced_velocity_thrust = InducedVelocityThrust::kTotal;
  // Rotor momentum ("ram") drag, not in the paper: the air that each disc
  // accelerates, mdot = rho pi R^2 V_ind, leaves with the vehicle's in-plane
  // velocity removed, a force -mdot v_inplane at the rotor. Without it the
  // printed model has almost no side force and the spanwise-tilt stage of
  // the benchmark runs away (rt_sim/README.md, "Model additions").
  bool rotor_momentum_drag = true;

  // Table A3: aerodynamics.
  Eigen::Vector3d ac_right_m{-0.0037, 0.1250, 0.0};  // d_AC,R
  Eigen::Vector3d ac_left_m{-0.0037, -0.1250, 0.0};  // d_AC,L
  double c_l_q = 3.1851;    // C_Lq
  double c_m_q = -2.4487;   // C_mq
  double c_y_beta = -0.0025;
  double c_y_p = 0.2620;
  double c_y_r = -0.0673;
  double c_roll_beta = -0.1604;  // C_l,beta
  double c_roll_p = -0.4506;
  double c_roll_r = 0.3107;
  double c_n_beta = 0.0390;
  double c_n_p = -0.1890;
  double c_n_r = 0.0028;

  // Table A4: ground contact.
  std::array<Eigen::Vector3d, 5> contact_points_m{};  // r_c,1..5 from the CG
  double contact_kp_per_s2 = 100.0;  // k_c,p (the paper's table prints 1/s)
  double contact_kv_per_s = 5.0;     // k_c,v (the paper's table prints 1/s^2)

  // Not in Appendix A, nor keys of config/xvert.yaml: the nominal vehicle
  // has them at these values, and only a dispersion (dispersion.hpp) moves
  // them, to give the plant what a real airframe may differ by.
  // elevon_effectiveness multiplies the deflection the aerodynamic curves
  // (A1)-(A3) see (a servo linkage or hinge that gives more or less than
  // commanded); wing_incidence_rad is added to the angle of attack of every
  // wing zone (a wing set on the fuselage at an angle).
  double elevon_effectiveness = 1.0;
  double wing_incidence_rad = 0.0;

  // Environment.
  double air_density_kgpm3 = 1.225;  // rho_a (not given in the paper; ARCHITECTURE.md, "Air density")
  double gravity_mps2 = 9.8065;      // g_0
};

struct SensorParams {
  // Table A5. The paper lists sigma without units; they are read as SI.
  Eigen::Vector3d acc_bias_mps2 = Eigen::Vector3d::Zero();
  double acc_sigma_mps2 = 0.05;
  Eigen::Vector3d gyr_bias_radps = Eigen::Vector3d::Zero();
  double gyr_sigma_radps = 0.03;
  // Scale factors of the accelerometer and gyroscope axes (1: exact), not in
  // Table A5 nor config/xvert.yaml; only a dispersion moves them.
  Eigen::Vector3d acc_scale = Eigen::Vector3d::Ones();
  Eigen::Vector3d gyr_scale = Eigen::Vector3d::Ones();
  double sonar_bias_m = 0.0;
  double sonar_sigma_m = 0.01;
  // HC-SR04 behaviour: no echo beyond the maximum range or when the beam
  // meets the ground too obliquely, and (paper 5.5) when the tail obstructs
  // the sonar at pitch angles beyond a limit. It then reports timeout_value_m.
  double sonar_max_range_m = 4.0;
  double sonar_max_incidence_deg = 60.0;
  double sonar_timeout_value_m = 4.0;
  bool sonar_obstruction_enabled = false;
  double sonar_obstruction_pitch_deg = 95.0;  // a few degrees past the vertical
};

}  // namespace xvert::sim
