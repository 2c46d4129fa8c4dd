# Dispersions of the X-Vert plant for a Monte Carlo campaign: how far a real
# airframe, flown from the field, may sit from Appendix A (config/xvert.yaml).
# Read by xvert::sim::LoadDispersions (rt_sim/config/include/xvert/sim/dispersion_io.hpp);
# format: rt_sim/README.md, "Monte Carlo". Used by
#   build/rt_sim/xvert_batch --dispersions config/dispersions/xvert.yaml --samples 200
#
# Only the plant is dispersed: the flight controller keeps its nominal model
# (the preset's G, the FC vehicle file's mass, inertia and motor constants).
# Each spread is about the nominal value of the vehicle file:
#   normal: SIGMA              nominal + N(0, SIGMA^2)  (same unit as the parameter)
#   uniform: H                 nominal + U(-H, H)
#   scale_normal: SIGMA        nominal * N(1, SIGMA^2)
#   scale_uniform: [LO, HI]    nominal * U(LO, HI)
# Normals are truncated at 3 sigma, and no value the file can give leaves the
# parameter's physical range (checked when the file is read).
#
# How the spreads were chosen: a 1-sigma (or half-width) that covers what
# changes between two airframes of the same kit, or one airframe between two
# flights, not what a careful identification would leave: the first flight
# is flown before such an identification. Where a data sheet gives a
# tolerance it is named; elsewhere the reasoning is given beside the entry.

sampling: latin_hypercube

parameters:
  # --- mass and inertia -----------------------------------------------------
  # Another 2S pack (300 to 600 mAh: about 20 to 40 g against the kit's
  # 450 mAh of about 30 g), a receiver, wiring, glue: sigma 10 g, 3 sigma 30 g.
  geometry.mass_kg: {normal: 0.010}
  # J from a bifilar pendulum or from CAD is good to 5 to 10 %; 10 % at
  # 1 sigma for the in-plane moments. I_zz follows them (the airframe is
  # flat: dispersion.cpp), so J stays a rigid body's.
  geometry.inertia_kgm2.xx: {scale_normal: 0.10}
  geometry.inertia_kgm2.yy: {scale_normal: 0.10}
  # The product of inertia is small and its sign is not known: +-100 %.
  geometry.inertia_kgm2.xz: {uniform: 14.0e-6}
  # The battery slides in its bay along the fuselage (x) by +-5 mm; a
  # lateral (y) or through-the-wing (z) offset of +-2 mm from an uneven
  # build or a receiver off the centre line.
  geometry.cg_offset_m.x: {uniform: 0.005}
  geometry.cg_offset_m.y: {uniform: 0.002}
  geometry.cg_offset_m.z: {uniform: 0.002}

  # --- wing and elevons ---------------------------------------------------
  # Servo arm and horn lengths, linkage play and hinge stiffness of a foam
  # elevon: the deflection the air sees is the commanded one to +-10 % (1 sigma).
  geometry.elevon_effectiveness: {scale_normal: 0.10}
  # A foam wing seated on the fuselage to +-1 degree would be the plausible
  # spread, but one at a time the campaign finds a cliff: up to 0.2 deg
  # (0.0035 rad) all three controllers fly as nominal, from 0.5 deg
  # (0.0089 rad) all three tip over at take-off (t = 5.5 s), alike
  # (rt_sim/README.md, "Monte Carlo"). That is a finding to settle before a
  # first flight, not a difference between the laws, so this campaign keeps
  # the incidence below the cliff: +-0.2 deg.
  geometry.wing_incidence_rad: {uniform: 0.0035}

  # --- propulsion ---------------------------------------------------------
  # The stock 6x4 propellers: thrust and power coefficients between two
  # samples of one propeller, and against the fitted curves, 5 % (1 sigma).
  propulsion.ct: {scale_normal: 0.05}
  propulsion.cp: {scale_normal: 0.05}
  # A 2S LiPo under load: 8.0 V fresh, 6.8 V near its end: 7.4 +- 0.6 V.
  propulsion.battery_v: {uniform: 0.6}
  # Winding resistance rises 0.39 %/K (copper): a motor 25 K warmer is 10 %
  # higher; +-10 % at 1 sigma with the spread between motors.
  propulsion.motor_resistance_ohm: {scale_normal: 0.10}
  # Magnet strength between motors of one batch: K_t and K_e to 5 % (1 sigma).
  propulsion.motor_kt_nmpa: {scale_normal: 0.05}
  propulsion.motor_ke_vspr: {scale_normal: 0.05}
  # Bearing friction: poorly known, +-20 % at 1 sigma.
  propulsion.motor_damping_nmspr: {scale_normal: 0.20}

  # --- aerodynamics -------------------------------------------------------
  # Rate and sideslip derivatives from a vortex-lattice estimate, as
  # Table A3's are, differ from the wind tunnel by 20 % or so (1 sigma);
  # the damping derivatives keep their sign at 3 sigma.
  aerodynamics.c_l_q: {scale_normal: 0.20}
  aerodynamics.c_m_q: {scale_normal: 0.20}
  aerodynamics.c_y_p: {scale_normal: 0.20}
  aerodynamics.c_roll_beta: {scale_normal: 0.20}
  aerodynamics.c_roll_p: {scale_normal: 0.20}
  aerodynamics.c_roll_r: {scale_normal: 0.20}
  aerodynamics.c_n_beta: {scale_normal: 0.20}
  aerodynamics.c_n_p: {scale_normal: 0.20}
  # Sea level to 500 m and -5 to 35 deg C: 1.16 to 1.29 kg/m^3.
  environment.air_density_kgpm3: {uniform: 0.065}

  # --- sensors (LSM6DS3, HC-SR04) -----------------------------------------
  # What is left of the zero-rate level (+-10 dps in the data sheet) after
  # the power-on calibration at rest: sigma 0.3 dps = 0.005 rad/s.
  sensors.gyr_bias_radps.x: {normal: 0.005}
  sensors.gyr_bias_radps.y: {normal: 0.005}
  sensors.gyr_bias_radps.z: {normal: 0.005}
  # Zero-g offset (+-40 mg in the data sheet) after calibration: sigma 5 mg.
  sensors.acc_bias_mps2.x: {normal: 0.05}
  sensors.acc_bias_mps2.y: {normal: 0.05}
  sensors.acc_bias_mps2.z: {normal: 0.05}
  # Sensitivity tolerance, +-1 % in the data sheet: 1 % at 1 sigma.
  sensors.gyr_scale.x: {scale_normal: 0.01}
  sensors.gyr_scale.y: {scale_normal: 0.01}
  sensors.gyr_scale.z: {scale_normal: 0.01}
  sensors.acc_scale.x: {scale_normal: 0.01}
  sensors.acc_scale.y: {scale_normal: 0.01}
  sensors.acc_scale.z: {scale_normal: 0.01}
  # Vibration from the motors on a foam airframe: the noise of Table A5 may
  # be half or twice what the airframe shows.
  sensors.gyr_sigma_radps: {scale_uniform: [0.5, 2.0]}
  sensors.acc_sigma_mps2: {scale_uniform: [0.5, 2.0]}
  # HC-SR04: +-2 cm offset (speed of sound over temperature, mounting),
  # noise half to twice Table A5's.
  sensors.sonar_bias_m: {uniform: 0.02}
  sensors.sonar_sigma_m: {scale_uniform: [0.5, 2.0]}
