# No dispersion: every sample of a campaign is the nominal plant of
# config/xvert.yaml, flown with its own sensor-noise (and turbulence) seed.
# A campaign of this file gives the spread that noise and turbulence alone
# leave on the metrics (scripts/experimental_mc.sh). A spread of exactly one
# is the nominal value bit for bit.
sampling: latin_hypercube

parameters:
  sensors.gyr_sigma_radps: {scale_uniform: [1.0, 1.0]}
