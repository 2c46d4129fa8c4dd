# Benchmark maneuver for vertical flight, paper 4.2 and Figure 6; metrics
# window of 4.4. Read by xvert::sim::LoadManeuver
# (rt_sim/config/include/xvert/sim/config_io.hpp); the fields are those of
# xvert::sim::ManeuverParams (rt_sim/include/xvert/sim/maneuver.hpp), and
# these are its defaults. Strict: every key is required.

name: benchmark
takeoff_time_s: 5.0      # take-off after 5 s [s], 4.2
climb_rate_mps: 0.5      # climb rate [m/s]; our choice, the paper gives none
hold_altitude_m: 2.0     # altitude held, h = -P_D [m], 4.2
stage_start_s: 15.0      # start of the first stage [s]; 75 s landing minus 3 axes x 4 stages x 5 s
stage_duration_s: 5.0    # each of the four stages +angle, 0, -angle, 0 [s], 4.2
angle_deg: 15.0          # rotation from hover, 15 deg = pi/12 rad, 4.2
first_sign: 1            # +1: the first stage rotates by +angle_deg
axis_order: "YZX"        # body axes in turn: pitch, yaw, roll, 4.2
landing_time_s: 75.0     # start of the vertical landing [s], 4.4 (metrics end at landing)
descent_rate_mps: 0.5    # descent rate [m/s]; our choice
end_time_s: 85.0         # end of the run [s]; our choice, after touchdown at 79 s
metric_start_s: 5.0      # metrics (62)-(63) from take-off [s], 4.4
metric_end_s: 75.0       # ... to landing [s], 4.4
