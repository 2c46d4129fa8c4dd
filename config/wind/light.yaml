# MIL-F-8785C light turbulence at low altitude (W20 = 15 kt = 7.7 m/s at
# 20 ft), with the matching mean wind from the west (blowing east) at the
# vehicle's height (the X-Vert flies below 10 ft, where the specification's
# scale lengths are held at their 10 ft values: L_w = 3.05 m, L_u = L_v =
# 23.1 m, sigma_w = 0.77 m/s, sigma_u = sigma_v = 1.51 m/s).
# Format: rt_sim/README.md, "Wind".
steady_ned_mps: [0.0, 5.0, 0.0]
start_s: 6.0                       # after the take-off (5 s in both maneuvers): rt_sim/README.md, "Wind"
turbulence:
  enabled: true
  wind_speed_6m: light
  min_airspeed_mps: 1.0
  seed: 1
gusts: []
