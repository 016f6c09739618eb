#!/usr/bin/env bash
# module_layers_test.sh SOURCE_DIR: the forbidden arrows of docs/architecture.md ("Modules and the
# arrows between them"), checked on the #include lines of every product file. Fails naming each
# file and include that crosses a layer it may not.
set -euo pipefail
src=$1
cd "$src"
failures=0
procs='learner|rollout_worker|expert_generator|monitor|tools'
# forbid WHAT PATTERN FILES...: PATTERN is an extended regex on the included path.
forbid() {
  local what=$1 pattern=$2
  shift 2
  local f
  for f in "$@"; do
    [ -f "$f" ] || continue
    local hits
    hits=$(grep -nE "^#include [<\"]($pattern)" "$f" || true)
    if [ -n "$hits" ]; then
      while IFS= read -r h; do
        echo "module_layers_test: $f:${h%%:*}: ${h#*:} ($what)" >&2
      done <<< "$hits"
      failures=$((failures + 1))
    fi
  done
}
files() { find "$@" -maxdepth 1 \( -name '*.h' -o -name '*.cc' \) 2>/dev/null | sort; }

forbid "base includes nothing of ours" "(process|sim|nn|config|rl|transport|eval|$procs)/|uavmec\.h|dds/" $(files common/base)
forbid "process knows only base" "(sim|nn|config|rl|transport|eval|$procs)/|uavmec\.h|dds/" $(files common/process)
forbid "sim knows nothing above it" "(nn|config|rl|transport|eval|process|$procs)/|.*\.pb\.h|uavmec\.h|dds/" $(files common/sim)
forbid "nn knows nothing above it" "(sim|config|rl|transport|eval|process|$procs)/|.*\.pb\.h|uavmec\.h|dds/" $(files common/nn)
forbid "config is below the algorithms and the transport" "(nn|rl|transport|eval|process|$procs)/|uavmec\.h|dds/" $(files common/config)
forbid "the algorithms know no DDS" "(transport|eval|process|$procs)/|uavmec\.h|dds/" $(files common/rl)
forbid "eval knows no DDS" "(transport|rl|$procs)/|uavmec\.h|dds/" $(files common/eval)
forbid "transport is below the processes" "(eval|$procs)/" $(files common/transport)
forbid "the worker's batch loop is transport-free" "transport/|uavmec\.h|dds/" \
  rollout_worker/worker.h rollout_worker/worker.cc rollout_worker/learner_link.h \
  rollout_worker/position_exchange.h rollout_worker/position_exchange.cc \
  rollout_worker/weights_follower.h rollout_worker/weights_follower.cc rollout_worker/batch_schedule.h
forbid "the learner's run driver and in-process feed are transport-free" "transport/|uavmec\.h|dds/" \
  learner/run_driver.h learner/run_driver.cc learner/inprocess.h learner/inprocess.cc
forbid "no tool needs DDS" "transport/|uavmec\.h|dds/|(learner|rollout_worker|expert_generator|monitor)/" $(files tools)
forbid "the monitor reads topics, not the learner" "(rl|learner|rollout_worker|expert_generator|tools)/" $(files monitor)
forbid "a process folder does not reach into another" "(rollout_worker|expert_generator|monitor|tools)/" $(files learner)
forbid "a process folder does not reach into another" "(learner|expert_generator|monitor|tools)/" $(files rollout_worker)
forbid "a process folder does not reach into another" "(learner|rollout_worker|monitor|tools)/" $(files expert_generator)

# The checks must have seen the tree: an empty folder list would pass anything.
[ -n "$(files common/rl)" ] && [ -f rollout_worker/worker.cc ] && [ -f learner/run_driver.cc ] || {
  echo "module_layers_test: $src does not look like the uavmec tree" >&2
  exit 1
}
if [ "$failures" -gt 0 ]; then
  echo "module_layers_test: $failures file(s) cross a forbidden arrow (docs/architecture.md)" >&2
  exit 1
fi
echo "module_layers_test: every include follows docs/architecture.md's arrows"
