# Experimental maneuver, paper 5.3 and Figure 15: take-off, hold 0.5 m, then
# q_2 references only (-10 deg about body y for 2 s, 0 for 2 s, +10 deg for
# 2 s), metrics over a 10 s window from 2 s before to 2 s after the 6 s of
# references, 5.5. Read by xvert::sim::LoadManeuver
# (rt_sim/config/include/xvert/sim/config_io.hpp); fields of
# xvert::sim::ManeuverParams. Strict: every key is required. The times the
# paper does not give (take-off, stage start, landing, end) are our choice.

name: experimental
takeoff_time_s: 5.0      # take-off [s]; our choice, as in 4.2
climb_rate_mps: 0.5      # climb rate [m/s]; our choice
hold_altitude_m: 0.5     # altitude held, P_D,ref = -0.5 m, 5.3
stage_start_s: 15.0      # first q_2 reference [s]; our choice (the paper first guides the UAV to the arena centre)
stage_duration_s: 2.0    # each stage lasts 2 s, 5.3
angle_deg: 10.0          # 10 deg about body y, 5.3
first_sign: -1           # the first rotation is -10 deg, 5.3
axis_order: "Y"          # pitch only, 5.3
landing_time_s: 25.0     # start of the landing [s]; our choice
descent_rate_mps: 0.5    # descent rate [m/s]; our choice
end_time_s: 30.0         # end of the run [s]; our choice, after touchdown at 26 s
metric_start_s: 13.0     # 2 s before the first reference (15 s), 5.5
metric_end_s: 23.0       # 2 s after the last reference ends (21 s): a 10 s window, 5.5
