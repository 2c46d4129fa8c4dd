# One MIL-F-8785C 1-cosine gust from the west, 2 m/s over 3 m, starting at
# 16 s of the experimental maneuver (in its hold at 0.5 m). In calm air the
# gust passes the hovering vehicle at min_airspeed_mps: rise time 3 s.
# Format: rt_sim/README.md, "Wind".
steady_ned_mps: [0.0, 0.0, 0.0]
start_s: 0.0                       # steady wind and turbulence from this time on (before: none)
turbulence:
  enabled: false
  wind_speed_6m: 0.0
  min_airspeed_mps: 1.0
  seed: 1
gusts:
  - amplitude_ned_mps: [0.0, 2.0, 0.0]
    length_m: 3.0
    start_s: 16.0
