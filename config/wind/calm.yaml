# Still air, the paper's assumption (2.1.1): the plant flies exactly as with
# no wind file. Format: rt_sim/README.md, "Wind".
steady_ned_mps: [0.0, 0.0, 0.0]    # the air's velocity, NED (blowing towards)
start_s: 0.0                       # steady wind and turbulence from this time on (before: none)
turbulence:
  enabled: false
  wind_speed_6m: 0.0               # W20: light | moderate | severe | m/s
  min_airspeed_mps: 1.0            # floor of V, the speed the frozen field passes the vehicle at
  seed: 1                          # mixed with each flight's noise seed
gusts: []
