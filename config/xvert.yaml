# X-Vert tail-sitter: vehicle and sensor parameters of Athayde, Moutinho and
# Azinheira, Robotics 2024, 13, 51, Appendix A (Tables A1-A5). Read by
# xvert::sim::LoadVehicle / LoadSensors (rt_sim/config/include/xvert/sim/config_io.hpp).
#
# Strict: every key below is required and no other key is accepted. SI units;
# vectors in body axes (x out of the nose, y right wing, z belly) from the CG.
# Each comment gives the paper's symbol, the unit and the table.

geometry:
  wingspan_m: 0.500            # b_w [m], Table A1
  mac_m: 0.154                 # c_w, mean aerodynamic chord [m], Table A1
  wing_area_m2: 0.077          # S_w [m^2], Table A1 (= b_w c_w; informational)
  mass_kg: 0.220               # m_uav [kg], Table A1
  inertia_kgm2:                # J_uav [kg m^2], Table A1; rows of the 3x3 matrix
    - [3.0e-3, 0.0, -14.0e-6]
    - [0.0, 6.2e-4, 0.0]
    - [-14.0e-6, 0.0, 3.5e-3]
  elevon_chord_m: 0.062        # c_f [m], Table A1
  elevon_span_m: 0.190         # b_f [m], Table A1 (b_e in the paper's 2.1.3)
  elevon_max_rad: 0.681        # delta_max [rad], Table A1
  # Table A1 also lists the wing sweep Lambda_w = 19.80 deg and the CG
  # position from the trailing edge d_CG = [0.130, 0, 0] m. They are
  # informational (all positions here are already taken from the CG) and so
  # not keys.

propulsion:
  prop_pos_right_m: [0.037, 0.144, 0.0]   # d_pr,R, right proprotor from the CG [m], Table A2
  prop_pos_left_m: [0.037, -0.144, 0.0]   # d_pr,L, left proprotor from the CG [m], Table A2
  prop_radius_m: 0.0625                   # r_prop [m], Table A2
  ct: [0.1342, -0.1196, -0.1281]          # [c_T,0, c_T,1, c_T,2] of C_T(J) [-], Table A2
  cp: [0.0522, -0.0146, -0.0602]          # [c_P,0, c_P,1, c_P,2] of C_P(J) [-], Table A2
  battery_v: 7.4                          # V_bat [V], Table A2
  motor_resistance_ohm: 0.25              # R_m [ohm], Table A2
  motor_ke_vspr: 3.7e-3                   # K_e [V s/rad], Table A2 (printed "V/(rad s)")
  rotor_inertia_kgm2: 4.2e-7              # J_pr [kg m^2], Table A2
  motor_kt_nmpa: 2.8e-3                   # K_t [N m/A], Table A2
  motor_damping_nmspr: 8.4e-6             # B_m [N m s/rad], Table A2
  # Thrust T in the induced-velocity quartic (14): "total" (both rotors; it
  # reproduces the paper's Omega_0 = 1167.167 rad/s) or "per_rotor"
  # (momentum theory per disc). Our choice, not a table entry: see
  # vehicle_params.hpp.
  induced_velocity_thrust: total
  # Rotor momentum (ram) drag -rho pi R^2 V_ind v_inplane at each rotor: not
  # in the paper, added so that the spanwise-tilt stage of the benchmark does
  # not run away (rt_sim/README.md, "Model additions"). false gives the printed model.
  rotor_momentum_drag: true

aerodynamics:
  ac_right_m: [-0.0037, 0.1250, 0.0]   # d_AC,R, right-wing aerodynamic centre from the CG [m], Table A3
  ac_left_m: [-0.0037, -0.1250, 0.0]   # d_AC,L, left-wing aerodynamic centre from the CG [m], Table A3
  c_l_q: 3.1851          # C_Lq, lift derivative for pitch rate [-], Table A3
  c_m_q: -2.4487         # C_mq, pitch damping [-], Table A3
  c_y_beta: -0.0025      # C_Y,beta, side force for side-slip [-], Table A3
  c_y_p: 0.2620          # C_Y,p, side force for roll rate [-], Table A3
  c_y_r: -0.0673         # C_Y,r, side force for yaw rate [-], Table A3
  c_roll_beta: -0.1604   # C_l,beta, roll static stability [-], Table A3
  c_roll_p: -0.4506      # C_l,p, roll damping [-], Table A3
  c_roll_r: 0.3107       # C_l,r, rolling moment for yaw rate [-], Table A3
  c_n_beta: 0.0390       # C_n,beta, yaw static stability [-], Table A3
  c_n_p: -0.1890         # C_n,p, yawing moment for roll rate [-], Table A3
  c_n_r: 0.0028          # C_n,r, yaw damping [-], Table A3

ground_contact:
  contact_points_m:          # r_c,1..5 from the CG [m], Table A4
    - [0.117, 0.0, 0.0]        # r_c,1: tip of the fuselage (nose)
    - [-0.147, 0.250, -0.073]  # r_c,2: wing corner 1
    - [-0.147, 0.250, 0.073]   # r_c,3: wing corner 2
    - [-0.147, -0.250, 0.073]  # r_c,4: wing corner 3
    - [-0.147, -0.250, -0.073] # r_c,5: wing corner 4
  contact_kp_per_s2: 100.0   # k_c,p, position gain [1/s^2], Table A4 (printed "1/s"; swapped with k_c,v)
  contact_kv_per_s: 5.0      # k_c,v, velocity gain [1/s], Table A4 (printed "1/s^2")

environment:
  air_density_kgpm3: 1.225   # rho_a [kg/m^3]; not given in the paper, reproduces its Omega_max = 1367.665 rad/s (ARCHITECTURE.md, "Air density")
  gravity_mps2: 9.8065       # g_0 [m/s^2]

sensors:
  acc_bias_mps2: [0.0, 0.0, 0.0]   # b_acc [m/s^2], Table A5
  acc_sigma_mps2: 0.05             # sigma_acc [m/s^2], Table A5 (printed without unit; read as SI)
  gyr_bias_radps: [0.0, 0.0, 0.0]  # b_gyr [rad/s], Table A5
  gyr_sigma_radps: 0.03            # sigma_gyr [rad/s], Table A5 (printed without unit; read as SI)
  sonar_bias_m: 0.0                # b_son [m], Table A5
  sonar_sigma_m: 0.01              # sigma_son [m], Table A5 (printed as a second "sigma_acc", no unit)
  # HC-SR04 behaviour (not in the paper's tables; defaults of SensorParams).
  sonar_max_range_m: 4.0             # no echo beyond this range [m] (HC-SR04 data sheet: 4 m)
  sonar_max_incidence_deg: 60.0      # no echo when the beam meets the ground more obliquely [deg]
  sonar_timeout_value_m: 4.0         # reading reported when there is no echo [m]
  sonar_obstruction_enabled: false   # tail obstructs the sonar beyond a pitch angle (paper 5.5)
  sonar_obstruction_pitch_deg: 95.0  # pitch beyond which the tail obstructs it [deg] (paper 5.5)
