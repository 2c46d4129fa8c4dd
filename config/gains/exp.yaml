# Gain preset "exp": flight tests, paper 5.4: estimators and altitude law
# (64), attitude controllers re-tuned for 100 Hz over Wi-Fi. Read by
# xvert::ctrl::LoadGains (controllers/config/include/xvert/ctrl/gains_config.hpp). Strict:
# every key is required. Gain vectors are the diagonals diag[x, y, z] of the
# paper's matrices.

name: exp
dt_s: 0.01                     # T_s,exp [s], 5.4 (100 Hz: the Nano 33 IoT could not keep 200 Hz over Wi-Fi)

estimators:
  beta_cf: 0.05                # beta_CF^exp [-], Madgwick gradient step (34), (64)
  alpha_cf: 0.905              # alpha_CF^exp [-], complementary filter weight (35), (64)
  # Time constant of the first-order LPF and HPF in (35) [s]. Our choice: the
  # paper gives no cut-off for these filters.
  velocity_filter_tau_s: 0.1

velocity:
  k_pd: 10.0                   # k_PD^exp [1/s^2], altitude gain (49), (64)
  k_u: 5.0                     # k_u^exp [1/s], vertical-velocity gain (49), (64)

# Diagonal of the control-effectiveness matrix G that NDI and INDI invert
# (56)-(57): the paper's printed (48), [rad/s^2 per rad of delta_a, per rad of
# delta_e, per unit of tau_r]. The model's own linearisation differs
# (xvert_trim; rt_sim/README.md, "Trim and G").
g_diag: [-25.492, -95.726, -274.151]

bnc:
  k_ap: [200.0, 500.0, 200.0]  # K_ap^exp = diag[200, 500, 200] [1/s^2] (51), 5.4
  k_ad: [20.0, 60.0, 20.0]     # K_ad^exp = diag[20, 60, 20] [1/s] (51), 5.4

ndi:
  k_w: [20.0, 20.0, 20.0]      # K_w^NDI,exp = diag[20, 20, 20] [1/s] (55), 5.4
  k_q: [10.0, 20.0, 10.0]      # K_q^NDI,exp = diag[10, 20, 10] [1/s] (55), 5.4

indi:
  k_w: [2.0, 5.0, 2.0]         # K_w^INDI,exp = diag[2, 5, 2] [1/s] (55), 5.4
  k_q: [5.0, 5.0, 5.0]         # K_q^INDI,exp = diag[5, 5, 5] [1/s] (55), 5.4
  omega_sd: 100.0              # omega_SD [rad/s], SD cut-off (58), 5.4 (printed with a "sim" superscript)
  zeta_sd: 2.0                 # zeta [-], SD damping (58), 3.4.3
  tau_cf: 0.0                  # tau_CF^exp [s]: 0 removes the command filter (59), 5.4
  lambda: 0.2                  # lambda^exp [-], increment scaling (57), 5.4
