# Gain preset "sim": pure simulation, paper 4.3 (estimators, altitude law)
# and 4.4.1 (attitude controllers). Read by xvert::ctrl::LoadGains
# (controllers/config/include/xvert/ctrl/gains_config.hpp). Strict: every key is required.
# Gain vectors are the diagonals diag[x, y, z] of the paper's matrices.

name: sim
dt_s: 0.005                    # T_s,cont [s], 4.3 (200 Hz)

estimators:
  beta_cf: 0.05                # beta_CF [-], Madgwick gradient step (34), 4.3
  alpha_cf: 0.99               # alpha_CF [-], complementary filter weight (35), 4.3
  # Time constant of the first-order LPF and HPF in (35) [s]. Our choice: the
  # paper gives no cut-off for these filters.
  velocity_filter_tau_s: 0.1

velocity:
  k_pd: 18.0                   # k_PD [1/s^2], altitude gain (49), 4.3
  k_u: 8.0                     # k_u [1/s], vertical-velocity gain (49), 4.3

# Diagonal of the control-effectiveness matrix G that NDI and INDI invert
# (56)-(57): the paper's printed (48), [rad/s^2 per rad of delta_a, per rad of
# delta_e, per unit of tau_r]. The model's own linearisation differs
# (xvert_trim; rt_sim/README.md, "Trim and G").
g_diag: [-25.492, -95.726, -274.151]

bnc:
  k_ap: [700.0, 700.0, 700.0]  # K_ap^sim = diag[700, 700, 700] [1/s^2] (51), 4.4.1
  k_ad: [60.0, 60.0, 60.0]     # K_ad^sim = diag[60, 60, 60] [1/s] (51), 4.4.1

ndi:
  k_w: [10.0, 50.0, 10.0]      # K_w^NDI,sim = diag[10, 50, 10] [1/s] (55), 4.4.1
  k_q: [5.0, 20.0, 5.0]        # K_q^NDI,sim = diag[5, 20, 5] [1/s] (55), 4.4.1

indi:
  k_w: [10.0, 10.0, 10.0]      # K_w^INDI,sim = diag[10, 10, 10] [1/s] (55), 4.4.1
  k_q: [5.0, 5.0, 5.0]         # K_q^INDI,sim = diag[5, 5, 5] [1/s] (55), 4.4.1
  omega_sd: 50.0               # omega_SD^sim [rad/s], SD cut-off (58), 4.4.1
  zeta_sd: 2.0                 # zeta [-], SD damping (58), 3.4.3
  tau_cf: 0.01                 # tau_CF^sim [s], command filter (59), 4.4.1
  lambda: 0.2                  # lambda^sim [-], increment scaling (57), 4.4.1
