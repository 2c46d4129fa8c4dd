#!/usr/bin/env bash
# The real flight as the yardstick (rt_sim/README.md, "The experimental
# maneuver against the real flight"): Monte Carlo campaigns of the
# experimental maneuver (5.3) with the exp gains (5.4), one uncertainty at a
# time on the nominal plant (turbulence intensity, loop delay, sensor noise,
# gyro bias), the plant dispersions alone, and all together; per controller
# the p5-p95 band of mean RMS_q and mu beside the paper's Tables 3 and 4 and
# where the paper's flight falls in it. Nothing is tuned to the tables.
#
#   bash scripts/experimental_mc.sh [SAMPLES]      (default 50 per campaign)
#
# Needs build/rt_sim/xvert_batch. Writes out/experimental_mc/<case>/ (the
# campaigns' CSVs), out/experimental_mc/table.txt and
# rt_sim/doc/experimental_mc.png.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
N="${1:-50}"
BATCH="$ROOT/build/rt_sim/xvert_batch"
OUT="$ROOT/out/experimental_mc"
[[ -x "$BATCH" ]] || { echo "experimental_mc: $BATCH missing (bash scripts/setup.sh)" >&2; exit 2; }
mkdir -p "$OUT/files"

# Wind files: the indoor file with another W20 (the wind speed at 6 m that
# sets the Dryden intensities; below 10 ft sigma_u,v = 0.196 W20, sigma_w =
# 0.1 W20).
for w in 1 2 4; do
  sed "s/^  wind_speed_6m: .*/  wind_speed_6m: $w.0/" "$ROOT/config/wind/indoor.yaml" > "$OUT/files/w20_$w.yaml"
done
# Sensor noise and gyro bias, through the dispersion machinery: a spread of
# exactly [K, K] is the nominal value times K for every sample.
for k in 2 4; do
  cat > "$OUT/files/noise_x$k.yaml" <<YAML
sampling: latin_hypercube
parameters:
  sensors.gyr_sigma_radps: {scale_uniform: [$k.0, $k.0]}
  sensors.acc_sigma_mps2: {scale_uniform: [$k.0, $k.0]}
YAML
done
cat > "$OUT/files/gyro_bias.yaml" <<YAML
sampling: latin_hypercube
parameters:
  sensors.gyr_bias_radps.x: {uniform: 0.02}
  sensors.gyr_bias_radps.y: {uniform: 0.02}
  sensors.gyr_bias_radps.z: {uniform: 0.02}
YAML

SEEDS="$ROOT/config/dispersions/seeds_only.yaml"
DISP="$ROOT/config/dispersions/xvert.yaml"
# case | dispersion file | extra options
CASES=(
  "nominal|$SEEDS|"
  "turb_W20_1|$SEEDS|--wind $OUT/files/w20_1.yaml"
  "turb_W20_2|$SEEDS|--wind $OUT/files/w20_2.yaml"
  "turb_W20_4|$SEEDS|--wind $OUT/files/w20_4.yaml"
  "delay_5ms|$SEEDS|--delay constant:5"
  "delay_10ms|$SEEDS|--delay constant:10"
  "delay_20ms|$SEEDS|--delay constant:20"
  "noise_x2|$OUT/files/noise_x2.yaml|"
  "noise_x4|$OUT/files/noise_x4.yaml|"
  "gyro_bias_0.02|$OUT/files/gyro_bias.yaml|"
  "dispersions|$DISP|"
  "all:disp+W20_2+5ms|$DISP|--wind $OUT/files/w20_2.yaml --delay constant:5"
)
for c in "${CASES[@]}"; do
  IFS='|' read -r name file extra <<< "$c"
  dir="$OUT/${name//[:+]/_}"
  echo "experimental_mc: $name ($N samples)" >&2
  # shellcheck disable=SC2086
  nice -n 10 "$BATCH" --gains "$ROOT/config/gains/exp.yaml" --maneuver "$ROOT/config/maneuver_experimental.yaml" \
    --dispersions "$file" --samples "$N" --no-plots --out "$dir" $extra > "$dir.log" 2>&1 ||
    { echo "experimental_mc: $name failed, see $dir.log" >&2; exit 1; }
  echo "$name|$dir/mc_samples.csv|$extra" >> "$OUT/cases.txt.new"
done
mv "$OUT/cases.txt.new" "$OUT/cases.txt"
/usr/bin/python3 "$ROOT/scripts/experimental_mc.py" --cases "$OUT/cases.txt" --samples "$N" \
  --png "$ROOT/rt_sim/doc/experimental_mc.png" | tee "$OUT/table.txt"

# The gyro bias one axis at a time (rt_sim/README.md: all of it is the roll
# gyro's, body x, the vertical at hover).
for ax in x y z; do
  printf 'sampling: latin_hypercube\nparameters:\n  sensors.gyr_bias_radps.%s: {uniform: 0.02}\n' "$ax" > "$OUT/files/gyro_bias_$ax.yaml"
  nice -n 10 "$BATCH" --gains "$ROOT/config/gains/exp.yaml" --maneuver "$ROOT/config/maneuver_experimental.yaml" \
    --dispersions "$OUT/files/gyro_bias_$ax.yaml" --samples 30 --no-plots --out "$OUT/gyro_bias_$ax" \
    > "$OUT/gyro_bias_$ax.log" 2>&1 || { echo "experimental_mc: gyro bias $ax failed" >&2; exit 1; }
  echo "gyro bias $ax only, +-0.02 rad/s, 30 flights:" | tee -a "$OUT/table.txt"
  grep -A4 "Cont\." "$OUT/gyro_bias_$ax.log" | tee -a "$OUT/table.txt"
done
