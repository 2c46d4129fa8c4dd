# MIL-F-8785C moderate turbulence at low altitude (W20 = 30 kt = 15.4 m/s at
# 20 ft: sigma_u = sigma_v = 3.03 m/s, sigma_w = 1.54 m/s below 10 ft), with
# a mean wind from the west of 10 m/s. Beyond what the X-Vert (0.4 kg, its
# hover slipstream about 11 m/s) can hold: a stress case.
# Format: rt_sim/README.md, "Wind".
steady_ned_mps: [0.0, 10.0, 0.0]
start_s: 6.0                       # after the take-off (5 s in both maneuvers): rt_sim/README.md, "Wind"
turbulence:
  enabled: true
  wind_speed_6m: moderate
  min_airspeed_mps: 1.0
  seed: 1
gusts: []
