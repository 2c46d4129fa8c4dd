# Sourced by the MCAP and Foxglove interop tests, once BUILD, SRC and HERE
# are set:
#   source "$HERE/rig_common.sh" NODE_SCRIPT BINARY...
# Exits 77 (skip) unless every BINARY (a path under $BUILD) is built;
# sources node_deps.sh for NODE_SCRIPT (Node, npm and the packages; NODE_DIR
# is where they are); makes OUT, a temporary folder, and PIDS, the processes
# the test starts, which are stopped with SIGINT and waited for on exit;
# OUT is then removed, unless XVERT_KEEP_OUT=1 (its folder is printed).
_rig_common_script=$1
shift
for _b in "$@"; do
  [ -x "$BUILD/$_b" ] || { echo "SKIP: $BUILD/$_b is not built"; exit 77; }
done
source "$HERE/node_deps.sh" "$_rig_common_script"
OUT=$(mktemp -d)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null; done
  if [ "${XVERT_KEEP_OUT:-0}" = 1 ]; then echo "outputs kept in $OUT"; else rm -rf "$OUT"; fi
}
trap cleanup EXIT
