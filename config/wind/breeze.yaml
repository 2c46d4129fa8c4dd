# A breeze of 0.5 m/s towards the north (on the belly at hover) with Dryden
# turbulence of W20 = 1 m/s (sigma_u,v 0.2 m/s, sigma_w 0.1 m/s below
# 10 ft), from the end of the experimental maneuver's climb. The nominal of
# config/dispersions/wind.yaml. Format: rt_sim/README.md, "Wind".
steady_ned_mps: [0.5, 0.0, 0.0]
start_s: 6.0
turbulence:
  enabled: true
  wind_speed_6m: 1.0
  min_airspeed_mps: 1.0
  seed: 1
gusts: []
