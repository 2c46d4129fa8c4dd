# Indoor air: no mean wind, draughts of about 0.1 m/s (W20 = 0.5 m/s:
# sigma_u = sigma_v = 0.098 m/s, sigma_w = 0.05 m/s below 10 ft), the
# paper's flight tests (5.3) were flown indoors. Also the vehicle's own
# recirculation near the walls and ground, which the model does not have.
# Format: rt_sim/README.md, "Wind".
steady_ned_mps: [0.0, 0.0, 0.0]
start_s: 6.0                       # from the end of the climb (5.3) on: rt_sim/README.md, "Wind"
turbulence:
  enabled: true
  wind_speed_6m: 0.5
  min_airspeed_mps: 1.0
  seed: 1
gusts: []
