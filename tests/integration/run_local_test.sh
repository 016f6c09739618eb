#!/usr/bin/env bash
# deploy/run_local.sh when one of its processes fails: the launcher must stop the run and name the
# process, not leave the learner waiting for the missing UAV for ever.
#   tests/integration/run_local_test.sh BIN_DIR SOURCE_DIR
# The failing process is a wrapper in a bin folder of its own: UAV 2's worker exits 3 at start,
# every other binary is the real one. Checked: run_local.sh exits 3 within 60 s, says which
# worker failed and where its log is, and leaves none of the run's processes behind (its TERM
# must reach the processes themselves, not shells around them). Then a run
# whose processes are all real finishes with exit 0 and its report (the path the fix must not
# break). One PASS/FAIL line per check; the exit code is the number of failures.
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 BIN_DIR SOURCE_DIR" >&2; exit 2; }
bin=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/uavmec-run-local.XXXXXX")
failures=0
cleanup() {
  pkill -KILL -f "$tmp/" 2>/dev/null || true
  if [ "$failures" -eq 0 ]; then rm -rf "$tmp"; else echo "logs kept in $tmp"; fi
}
trap cleanup EXIT
check() {  # check NAME CONDITION...
  local name=$1
  shift
  if "$@"; then echo "PASS: $name"; else echo "FAIL: $name"; failures=$((failures + 1)); fi
}

mkdir -p "$tmp/bin"
for b in uavmec_learner uavmec_expert uavmec_eval uavmec_plot; do ln -s "$bin/$b" "$tmp/bin/$b"; done
cat > "$tmp/bin/uavmec_worker" <<EOF
#!/usr/bin/env bash
prev=""
for a in "\$@"; do
  if [ "\$prev" = --uav ] && [ "\$a" = 2 ]; then echo "injected failure of UAV 2" >&2; exit 3; fi
  prev=\$a
done
exec "$bin/uavmec_worker" "\$@"
EOF
chmod +x "$tmp/bin/uavmec_worker"

small=(--algo ppo --episodes 16 --replicas 2)
set +e
UAVMEC_BIN=$tmp/bin timeout 60 "$src/deploy/run_local.sh" "${small[@]}" --out "$tmp/failing/run" \
  > "$tmp/failing.out" 2> "$tmp/failing.err"
rc=$?
set -e
check "a failing worker ends the run with its exit code (got $rc, 124 is the 60 s timeout)" \
  [ "$rc" -eq 3 ]
check "the launcher names the failed worker and its log" \
  grep -q "the worker of group 0, UAV 2 exited with code 3; stopping the run (its log: $tmp/failing/run/worker_g0_u2.log)" \
  "$tmp/failing.err"
check "the worker's own last words are shown" grep -q "injected failure of UAV 2" "$tmp/failing.err"
none_left() { ! pgrep -f "$1" > /dev/null; }  # a function: a bash -c would match itself
check "no process of the failed run is left" none_left "$tmp/failing/run"

set +e
UAVMEC_BIN=$bin timeout 120 "$src/deploy/run_local.sh" "${small[@]}" --out "$tmp/good/run" \
  > "$tmp/good.out" 2> "$tmp/good.err"
rc=$?
set -e
check "a fault-free run finishes (exit $rc)" [ "$rc" -eq 0 ]
check "and writes its report" [ -s "$tmp/good/run/report.json" ]
exit "$failures"
