#!/usr/bin/env bash
# xvert_trim --dispersions: the hover throttle of each dispersed airframe,
# drawn as xvert_batch and xvert_hil_tune draw them. Checks: the same
# (file, seed) gives the same output twice; the count of airframes that
# cannot hover equals the listed ones, and the committed file's seed 1 has
# such an airframe among its 16 (the tuner's default training set); the
# nominal line is the plain trim's tau_t0; a missing file is one line and
# exit 2. Then xvert_hil_tune replay --max-hover-throttle 0.9 on the same
# (file, seed) sets aside exactly the airframes xvert_trim lists above 0.9,
# and flies the others.
#
#   bash tests/integration/trim_dispersions.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
BUILD="$1"
ROOT="$2"
TRIM="$BUILD/rt_sim/xvert_trim"
FILE="$ROOT/config/dispersions/xvert.yaml"
fail() { echo "FAIL: $*"; exit 1; }

a="$("$TRIM" --dispersions "$FILE" --samples 16 --dispersion-seed 1)"
b="$("$TRIM" --dispersions "$FILE" --samples 16 --dispersion-seed 1)"
echo "$a"
[[ "$a" == "$b" ]] || fail "two runs of the same (file, seed) differ"
listed="$(grep -c 'cannot hover$' <<<"$a" || true)"
counted="$(sed -n 's/^cannot hover (tau_t0 > 1): \([0-9]*\) of 16 .*/\1/p' <<<"$a")"
[[ -n "$counted" ]] || fail "no count line"
[[ "$listed" == "$counted" ]] || fail "listed $listed airframes that cannot hover, counted $counted"
(( counted >= 1 )) || fail "seed 1 of the committed file has an airframe that cannot hover; none found"
nominal="$("$TRIM" | sed -n 's/^  tau_t0 \[-\] *\([0-9.]*\).*/\1/p')"
grep -q "nominal tau_t0 $nominal" <<<"$a" || fail "the nominal tau_t0 is not the plain trim's ($nominal)"
c="$("$TRIM" --dispersions "$FILE" --samples 16 --dispersion-seed 2)"
[[ "$a" != "$c" ]] || fail "another seed gave the same airframes"
set +e
err="$("$TRIM" --dispersions "$ROOT/config/no_such_file.yaml" 2>&1 >/dev/null)"
rc=$?
set -e
(( rc == 2 )) || fail "a missing file: exit $rc, not 2"
grep -q "^xvert_trim: " <<<"$err" || fail "a missing file: no one-line error ($err)"
# The tuner's screen and xvert_trim agree airframe by airframe.
want="$(awk '$1 ~ /^[0-9]+$/ && $2 > 0.9 {print $1}' <<<"$a" | paste -sd' ')"
[[ -n "$want" ]] || fail "no airframe above 0.9 listed"
r="$("$BUILD/hil_server/xvert_hil_tune" replay --controller INDI --gains "$ROOT/config/gains/hitl.yaml" --seeds 1 --delay constant:1.5 \
      --dispersions "$FILE" --samples 16 --dispersion-seed 1 --max-hover-throttle 0.9 --max-crash-fraction 1 \
      --flown-rms-q 1 2>&1 || true)"
line="$(grep '^replay over ' <<<"$r")" || fail "no replay line: $r"
n_want=$(wc -w <<<"$want")
got="$(sed -n 's/.*set aside (hover throttle above 0.9: samples\{0,1\} \([0-9, ]*\))).*/\1/p' <<<"$line" | tr -d ',')"
[[ "$got" == "$want" ]] || fail "the tuner set aside '$got', xvert_trim lists '$want' above 0.9: $line"
grep -q "^replay over $((16 - n_want)) dispersed plants x 1 seeds (.*, $n_want more drawn and set aside" <<<"$line" ||
  fail "the tuner flew the wrong count: $line"
echo "PASS: $counted of 16 airframes cannot hover (seed 1), nominal tau_t0 $nominal; the tuner sets aside samples $want (above 0.9)"
