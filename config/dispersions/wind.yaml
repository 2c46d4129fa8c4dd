# The air of an indoor flight, dispersed: a breeze of 0 to 1 m/s from any
# direction and turbulence of W20 0.5 to 2 m/s, about the nominal of
# config/wind/breeze.yaml (0.5 m/s, W20 1 m/s). Only the wind: the plant is
# the nominal one. Format: rt_sim/README.md, "Monte Carlo" and "Wind".
#   build/rt_sim/xvert_batch --gains config/gains/exp.yaml \
#     --maneuver config/maneuver_experimental.yaml \
#     --wind config/wind/breeze.yaml --dispersions config/dispersions/wind.yaml --samples 50
sampling: latin_hypercube

parameters:
  wind.steady_speed_mps: {uniform: 0.5}
  wind.steady_direction_deg: {uniform: 180.0}
  wind.turbulence_w20_mps: {scale_uniform: [0.5, 2.0]}
