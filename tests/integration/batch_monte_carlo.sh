#!/usr/bin/env bash
# xvert_batch's plant apart from the FC's model, and its Monte Carlo mode,
# as a user runs them (rt_sim/README.md, "Monte Carlo"):
# 1. --fc-vehicle naming the plant's own file leaves the flight bit for bit
#    as the default; a heavier FC vehicle changes it.
# 2. A campaign's results do not depend on the number of threads: the CSV
#    files of 1 and 2 threads are byte-identical; the table has a row per
#    controller and the sensitivity table a row per dispersed parameter.
# 3. A mismatch sweep writes one row per (controller, factor).
# 4. A bad dispersion file stops with exit status 2 and one line on stderr
#    naming the file, line and key.
set -uo pipefail
BUILD=$1
SRC=$2
BATCH="$BUILD/rt_sim/xvert_batch"
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# 1. The FC's vehicle.
"$BATCH" --exact --no-plots --controllers NDI,INDI --out "$OUT/a" >"$OUT/a.txt" 2>&1 || fail "default run: $(tail -3 "$OUT/a.txt")"
"$BATCH" --exact --no-plots --controllers NDI,INDI --fc-vehicle "$SRC/config/xvert.yaml" --out "$OUT/b" >"$OUT/b.txt" 2>&1 \
  || fail "--fc-vehicle run: $(tail -3 "$OUT/b.txt")"
sed 's/0.220 /0.260 /' "$SRC/config/xvert.yaml" >"$OUT/heavier.yaml"
grep -q 'mass_kg: 0.260 ' "$OUT/heavier.yaml" || fail "could not write the heavier vehicle"
"$BATCH" --exact --no-plots --controllers NDI,INDI --fc-vehicle "$OUT/heavier.yaml" --out "$OUT/c" >"$OUT/c.txt" 2>&1
[ "$(grep -c '^exact ' "$OUT/a.txt")" -eq 2 ] || fail "no exact lines in the default run"
diff <(grep '^exact ' "$OUT/a.txt") <(grep '^exact ' "$OUT/b.txt") >/dev/null || fail "the plant's own file as --fc-vehicle changed the flight"
for k in NDI INDI; do
  [ "$(grep "^exact $k:" "$OUT/a.txt")" != "$(grep "^exact $k:" "$OUT/c.txt")" ] || fail "$k: a heavier FC vehicle did not change the flight"
done
echo "PASS: --fc-vehicle: the plant's own file is bit-identical to the default, a heavier one changes NDI and INDI"

# 2. A small campaign on 1 and 2 threads.
D="$SRC/config/dispersions/xvert.yaml"
for t in 1 2; do
  "$BATCH" --dispersions "$D" --samples 6 --seed 3 --threads $t --no-plots --out "$OUT/mc$t" >"$OUT/mc$t.txt" 2>&1 \
    || fail "campaign on $t threads: $(tail -3 "$OUT/mc$t.txt")"
done
for f in mc_samples.csv mc_summary.csv mc_sensitivity.csv; do
  cmp -s "$OUT/mc1/$f" "$OUT/mc2/$f" || fail "$f differs between 1 and 2 threads"
done
rows=$(($(grep -vc '^#' "$OUT/mc1/mc_samples.csv") - 1))
[ "$rows" -eq 18 ] || fail "mc_samples.csv has $rows flights, expected 3 controllers x 6"
for k in BNC NDI INDI; do
  grep -Eq "^  $k +[0-9.]+ " "$OUT/mc1.txt" || fail "no Monte Carlo row for $k"
done
params=$(grep -c '^  [a-z]*\.[a-z_]' "$OUT/mc1.txt")
expected=$(grep -c '^  [a-z]*\.[a-z0-9_.]*: {' "$D")
[ "$params" -eq "$expected" ] || fail "sensitivity table has $params parameter rows, the file disperses $expected"
echo "PASS: 6-sample campaign: CSV files identical on 1 and 2 threads, 18 flights, $params sensitivity rows"

# 3. A mismatch sweep of the FC's G.
"$BATCH" --sweep-fc-scale g:0.5:2:3 --controllers NDI,INDI --no-plots --out "$OUT/sw" >"$OUT/sw.txt" 2>&1 \
  || fail "sweep: $(tail -3 "$OUT/sw.txt")"
rows=$(($(grep -vc '^#' "$OUT/sw/fc_sweep_g.csv") - 1))
[ "$rows" -eq 6 ] || fail "fc_sweep_g.csv has $rows rows, expected 2 controllers x 3 factors"
echo "PASS: sweep of the FC's G: $rows rows"

# 4. Bad dispersion files.
refuse() {  # NAME TEXT EXPECTED-STDERR-LINE
  local f="$OUT/$1.yaml" rc
  printf '%b' "$2" >"$f"
  "$BATCH" --dispersions "$f" --samples 2 --no-plots --out "$OUT/bad" >"$OUT/bad.out" 2>"$OUT/bad.err"; rc=$?
  [ "$rc" -eq 2 ] || fail "$1: exit $rc, expected 2"
  [ "$(wc -l <"$OUT/bad.err")" -eq 1 ] || fail "$1: not one stderr line: $(cat "$OUT/bad.err")"
  [ "$(cat "$OUT/bad.err")" = "xvert_batch: $f$3" ] || fail "$1: got '$(cat "$OUT/bad.err")'"
  echo "PASS: $1: $(cat "$OUT/bad.err")"
}
H='sampling: latin_hypercube\nparameters:\n'
refuse unknown "$H  geometry.mas_kg: {normal: 0.01}\n" \
  ":3: unknown key 'parameters.geometry.mas_kg' (did you mean 'geometry.mass_kg'?)"
refuse negative_mass "$H  geometry.mass_kg: {normal: 0.1}\n" \
  ":3: key 'parameters.geometry.mass_kg.normal' = '0.1': normal reaches -0.08 kg at -3 sigma from the nominal 0.22; geometry.mass_kg must be in (0, inf)"
refuse empty "" ":1: missing key 'parameters': the file is empty, nothing to disperse"
