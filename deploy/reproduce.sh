#!/usr/bin/env bash
# The paper's comparison (Liu et al., Sec. IV) in one command:
#   deploy/reproduce.sh [--episodes N] [--seeds K] [--methods LIST] [--out DIR] [--config F] [--dds]
# Trains every (method, seed) cell, seeds 1..K, in process (bit-identical to a sync run over DDS,
# docs/architecture.md) or with --dds through deploy/run_local.sh; evaluates every learned policy,
# and Random and the Expert, on the same tasks; then uavmec_compare writes into DIR fig3a/b/c.svg
# and .png, results.md, results.json and claims.md (a verdict on each claim C1-C9).
#   --episodes N   training episodes per cell (default 4000, docs/learning.md's budget: 15-20 min
#                  for the five methods x 5 seeds here; 60000 is the paper's budget)
#   --seeds K      seeds per learned method (default 5)
#   --methods L    comma-separated, from the learned methods uavmec_learner --algo accepts and
#                  random, expert (default: every learned method the learner can train, then
#                  random and expert)
#   --out DIR      job folder (default runs/reproduce); DIR/cells/M_sS holds one cell
#   --config F     scenario and settings (default deploy/configs/paper.pbtxt)
#   --dds          train every cell over DDS with deploy/run_local.sh
# Resumes: a cell whose checkpoint has N episodes and whose evaluation is newer is not trained
# again; an interrupted in-process cell continues from its last checkpoint. Binaries come from
# UAVMEC_BIN (default build/bin).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${UAVMEC_BIN:-$here/build/bin}
episodes=4000 seeds=5 methods_arg="" out=$here/runs/reproduce dds=0
config=$here/deploy/configs/paper.pbtxt
eval_episodes=20 eval_seed=2026
# Seconds per training episode in process on this 2-core machine, unloaded: the ETA's start, scaled
# by how fast the methods timed in this job ran against their own entry; others get "other".
prior_rates="ppo 0.0025 dppoil 0.0029 mappo 0.0022 ddpg 0.008 maddpg 0.016 other 0.005"

while [ $# -gt 0 ]; do
  case "$1" in
    --episodes) episodes=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --methods) methods_arg=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --dds) dds=1; shift ;;
    -h|--help) awk 'NR > 1 && /^#/ {sub(/^# ?/, ""); print; next} NR > 1 {exit}' "$0"; exit 0 ;;
    *) echo "reproduce.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
die() { echo "reproduce.sh: $*" >&2; exit 2; }
[[ $episodes =~ ^[1-9][0-9]*$ ]] || die "--episodes must be a positive integer"
[[ $seeds =~ ^[1-9][0-9]*$ ]] || die "--seeds must be a positive integer"
for b in uavmec_learner uavmec_eval uavmec_compare; do
  [ -x "$bin/$b" ] || die "$bin/$b missing: run 'bash deploy/setup.sh build' first (or set UAVMEC_BIN)"
done
command -v rsvg-convert >/dev/null || die "rsvg-convert missing (Debian package librsvg2-bin; deploy/setup.sh installs it)"
[ -f "$config" ] || die "config $config not found"
config=$(cd "$(dirname "$config")" && pwd)/$(basename "$config")
mkdir -p "$out"
out=$(cd "$out" && pwd)

# The learned methods are the learner's to say: the names its --algo accepts, in the paper's order
# first. A name is kept only if the learner can train it (a one-batch probe), so a method whose
# implementation has not landed yet drops out of the default list instead of failing the job.
accepted=$("$bin/uavmec_learner" --help | sed -n 's/.*--algo[^{]*{\([^}]*\)}.*/\1/p' | tr ',' ' ')
[ -n "$accepted" ] || die "cannot read the algorithm names from '$bin/uavmec_learner --help'"
ordered=()
for m in dppoil ppo mappo ddpg maddpg $accepted; do
  [[ " $accepted " == *" $m "* ]] || continue
  [[ " ${ordered[*]-} " == *" $m "* ]] || ordered+=("$m")
done
probe_dir=$(mktemp -d)
trap 'rm -rf "$probe_dir"' EXIT
trainable() {  # trainable M: can the learner train M? Prints its error otherwise.
  local m=$1
  if "$bin/uavmec_learner" --inprocess --quiet --config "$config" --algo "$m" --seed 1 --episodes 1 \
      --out "$probe_dir/$m" > "$probe_dir/$m.log" 2>&1; then
    return 0
  fi
  tail -n 1 "$probe_dir/$m.log"
  return 1
}
methods=()
if [ -z "$methods_arg" ]; then
  for m in "${ordered[@]}"; do
    if why=$(trainable "$m"); then methods+=("$m"); else echo "skipping $m: $why"; fi
  done
  methods+=(random expert)
else
  IFS=, read -r -a requested <<< "$methods_arg"
  for m in "${requested[@]}"; do
    [ -n "$m" ] || continue
    [[ " ${methods[*]-} " == *" $m "* ]] && continue
    if [ "$m" = random ] || [ "$m" = expert ]; then
      methods+=("$m")
    elif [[ " ${ordered[*]} " == *" $m "* ]]; then
      why=$(trainable "$m") || die "uavmec_learner cannot train '$m': $why"
      methods+=("$m")
    else
      die "unknown method '$m' (the learner accepts: ${ordered[*]}; baselines: random, expert)"
    fi
  done
fi
learned=()
for m in "${methods[@]}"; do [ "$m" = random ] || [ "$m" = expert ] || learned+=("$m"); done
[ ${#methods[@]} -gt 0 ] || die "no method to run"

# Every cell and baseline runs the job's config: --config with every field written out, except
# that DDPG's and MADDPG's checkpoints leave the replay out (docs/model.md section 9): with it a
# checkpoint grows to 1.46 GB and is rewritten every run.checkpoint_every_updates; without it a
# resumed off-policy cell refills its buffer instead of continuing bit for bit.
"$bin/uavmec_learner" --print-config --config "$config" |
  sed 's/^\(  checkpoint_replay:\) true$/\1 false/' > "$out/config.pbtxt.new"
# A job folder holds one budget on one scenario: mixing them would average unlike cells.
effective=$(sha256sum < "$out/config.pbtxt.new" | cut -c1-16)
job="episodes=$episodes config=$effective evaluation=${eval_episodes}x$eval_seed"
if [ -f "$out/job.conf" ] && [ "$(cat "$out/job.conf")" != "$job" ]; then
  rm -f "$out/config.pbtxt.new"
  die "$out holds another job ($(cat "$out/job.conf")); use another --out or the same settings"
fi
mv "$out/config.pbtxt.new" "$out/config.pbtxt"
echo "$job" > "$out/job.conf"
source_config=$config
config=$out/config.pbtxt

start=$(date +%s)
log() { echo "$(date '+%F %T') $*" >> "$out/job.log"; }
log "start: methods ${methods[*]}, $seeds seeds, $episodes episodes, config $source_config, $([ $dds = 1 ] && echo dds || echo in-process)"
fmt_time() {
  local t=${1%.*}
  [ "$t" -ge 3600 ] && printf '%dh%02dm' $((t / 3600)) $((t % 3600 / 60)) && return
  printf '%dm%02ds' $((t / 60)) $((t % 60))
}
is_tty=0
[ -t 1 ] && is_tty=1

child=""
on_interrupt() {
  if [ -n "$child" ]; then
    kill -TERM "$child" 2>/dev/null || true
    wait "$child" 2>/dev/null || true
  fi
  echo
  echo "reproduce.sh: interrupted; the same command resumes (finished cells are kept)" >&2
  exit 130
}
trap on_interrupt INT TERM

trained_episodes() {  # episodes of a cell whose learner finished (DIR/trained), else of its checkpoint
  if [ -f "$1/trained" ] && [ "$1/trained" -nt "$1/latest.ckpt" ]; then
    cat "$1/trained"
  else
    ckpt_episodes "$1"
  fi
}
ckpt_episodes() {  # episodes learned in DIR/latest.ckpt, 0 if none or unreadable
  [ -f "$1/latest.ckpt" ] || { echo 0; return; }
  "$bin/uavmec_compare" --checkpoint-episodes "$1/latest.ckpt" 2>/dev/null || echo 0
}
evaluated() {  # evaluated DIR: its evaluation is complete and newer than its checkpoint
  [ -f "$1/report.json" ] && [ -f "$1/trace.jsonl" ] && [ "$1/report.json" -nt "$1/latest.ckpt" ]
}
metrics_episodes() {  # the episodes column of the last row of DIR/metrics.csv (0 if none)
  [ -f "$1/metrics.csv" ] || { echo 0; return; }
  local col
  col=$(head -n 1 "$1/metrics.csv" | tr ',' '\n' | grep -n -x episodes | cut -d: -f1 || true)
  local e
  e=$(tail -n 1 "$1/metrics.csv" | awk -F, -v c="${col:-3}" '{print ($c ~ /^[0-9]+$/) ? $c : 0}')
  echo "${e:-0}"
}
evaluate() {  # evaluate DIR: the learned policy on the evaluation tasks, report and trace
  local dir=$1
  "$bin/uavmec_eval" --checkpoint "$dir/latest.ckpt" --episodes "$eval_episodes" --seed "$eval_seed" \
    --out "$dir/report.json.tmp" --trace "$dir/trace.jsonl.tmp" > "$dir/eval.log" 2>&1 ||
    { tail -n 3 "$dir/eval.log" >&2; die "evaluation of $dir failed (see $dir/eval.log)"; }
  mv "$dir/trace.jsonl.tmp" "$dir/trace.jsonl"
  mv "$dir/report.json.tmp" "$dir/report.json"
}

# The work left, and the seconds per episode of each method measured so far.
declare -A todo rate
cells=()
# Seed-major: after the first round every method has a cell and a measured pace, so partial results
# cover every method and the ETA is right early.
for ((s = 1; s <= seeds; s++)); do
  for m in "${learned[@]}"; do
    dir=$out/cells/${m}_s$s
    have=$(trained_episodes "$dir")
    if [ "$have" -ge "$episodes" ]; then left=0; elif [ $dds = 1 ]; then left=$episodes; else left=$((episodes - have)); fi
    todo[$m,$s]=$left
    cells+=("$m $s")
  done
done
eta() {  # eta CELL EPISODES_LEFT_IN_IT: seconds for it and every cell after it, one awk call
  local current=$1 left_now=$2 c m s after=0 rest="" rates=""
  for c in "${cells[@]}"; do
    m=${c% *} s=${c#* }
    [ "$after" = 1 ] && rest+="$m ${todo[$m,$s]} "
    [ "$c" = "$current" ] && after=1
  done
  for m in "${!rate[@]}"; do rates+="$m ${rate[$m]} "; done
  # A method not timed yet runs at its prior, scaled by the timed methods' mean measured/prior.
  awk -v cur="${current% *}" -v left="$left_now" -v rest="$rest" -v rates="$rates" \
      -v priors="$prior_rates" '
    function pace(m) {
      if (m in got) return got[m]
      return (m in prior ? prior[m] : prior["other"]) * scale
    }
    BEGIN {
      n = split(priors, p, " ")
      for (i = 1; i < n; i += 2) prior[p[i]] = p[i + 1]
      n = split(rates, r, " "); k = 0; ratio = 0
      for (i = 1; i < n; i += 2) {
        got[r[i]] = r[i + 1]; k++
        ratio += r[i + 1] / (r[i] in prior ? prior[r[i]] : prior["other"])
      }
      scale = k ? ratio / k : 1
      t = left * pace(cur)
      n = split(rest, q, " ")
      for (i = 1; i < n; i += 2) t += q[i + 1] * pace(q[i])
      printf "%d\n", t
    }'
}

n_cells=${#cells[@]} done_cells=0
for c in "${cells[@]}"; do
  m=${c% *} s=${c#* }
  dir=$out/cells/${m}_s$s
  if [ "${todo[$m,$s]}" -eq 0 ]; then
    evaluated "$dir" || evaluate "$dir"
    done_cells=$((done_cells + 1))
    continue
  fi
  mkdir -p "$dir"
  have=$(ckpt_episodes "$dir")
  if [ $dds = 1 ]; then
    # The launcher starts a fresh run; a partial DDS cell starts again.
    rm -rf "$dir" && mkdir -p "$dir"
    "$here/deploy/run_local.sh" --algo "$m" --seed "$s" --episodes "$episodes" --config "$config" \
      --out "$dir" > "$dir/run_local.log" 2>&1 &
    logfile=$dir/run_local.log
  elif [ "$have" -gt 0 ]; then
    # Rows past the checkpoint were learned again after it; the resumed run appends them anew.
    awk -F, -v e="$have" 'NR == 1 {for (i = 1; i <= NF; i++) if ($i == "episodes") c = i; print; next}
                          $c <= e' "$dir/metrics.csv" > "$dir/metrics.csv.tmp"
    mv "$dir/metrics.csv.tmp" "$dir/metrics.csv"
    log "resume $m seed $s at $have episodes"
    "$bin/uavmec_learner" --inprocess --quiet --resume "$dir" --episodes "$episodes" --out "$dir" \
      > "$dir/learner.log" 2>&1 &
    logfile=$dir/learner.log
  else
    rm -f "$dir/metrics.csv"
    "$bin/uavmec_learner" --inprocess --quiet --config "$config" --algo "$m" --seed "$s" \
      --episodes "$episodes" --out "$dir" > "$dir/learner.log" 2>&1 &
    logfile=$dir/learner.log
  fi
  child=$!
  cell_start=$(date +%s)
  first=$(metrics_episodes "$dir")
  [ $is_tty = 0 ] && echo "[$done_cells/$n_cells cells] $m seed $s: training ($episodes episodes)"
  shown=-1
  while kill -0 "$child" 2>/dev/null; do
    if [ $is_tty = 1 ] && [ "$SECONDS" -ne "$shown" ]; then
      shown=$SECONDS
      now_e=$(metrics_episodes "$dir")
      spent=$(( $(date +%s) - cell_start ))
      # The cell's own pace once it has gone far enough to measure; before that, the method's.
      if [ $((now_e - first)) -gt $((episodes / 20)) ] && [ "$spent" -gt 0 ]; then
        rate[$m]=$(awk -v t="$spent" -v e="$((now_e - first))" 'BEGIN {print t / e}')
      fi
      printf '\r[%d/%d cells done] %s seed %d: %d/%d episodes | elapsed %s | ETA %s\033[K' \
        "$done_cells" "$n_cells" "$m" "$s" "$now_e" "$episodes" "$(fmt_time $(( $(date +%s) - start )))" \
        "$(fmt_time "$(eta "$c" $((episodes - now_e)))")"
    fi
    sleep 0.25
  done
  set +e
  wait "$child"
  rc=$?
  set -e
  child=""
  if [ $rc -ne 0 ]; then
    echo
    tail -n 5 "$logfile" >&2
    die "training $m seed $s failed (exit $rc); see $logfile"
  fi
  spent=$(( $(date +%s) - cell_start ))
  # The learner exits 0 only once its checkpoint holds the budget; the marker spares a resumed job
  # reading every checkpoint again.
  metrics_episodes "$dir" > "$dir/trained"
  trained=$(( $(cat "$dir/trained") - have ))
  [ $dds = 1 ] && trained=$(cat "$dir/trained")
  [ "$trained" -gt 0 ] && rate[$m]=$(awk -v t="$spent" -v e="$trained" 'BEGIN {print t / e}')
  todo[$m,$s]=0
  log "trained $m seed $s: $trained episodes in ${spent}s"
  evaluate "$dir"
  done_cells=$((done_cells + 1))
done
[ $is_tty = 1 ] && [ "$n_cells" -gt 0 ] && printf '\r[%d/%d cells done] training finished in %s\033[K\n' \
  "$done_cells" "$n_cells" "$(fmt_time $(( $(date +%s) - start )))"

# Random and the Expert on the same tasks: same config, same evaluation seed.
for p in random expert; do
  [[ " ${methods[*]} " == *" $p "* ]] || continue
  dir=$out/baselines/$p
  [ -f "$dir/report.json" ] && [ -f "$dir/trace.jsonl" ] && continue
  mkdir -p "$dir"
  "$bin/uavmec_eval" --policy "$p" --config "$config" --episodes "$eval_episodes" --seed "$eval_seed" \
    --out "$dir/report.json.tmp" --trace "$dir/trace.jsonl.tmp" > "$dir/eval.log" 2>&1 ||
    { tail -n 3 "$dir/eval.log" >&2; die "evaluation of $p failed"; }
  mv "$dir/trace.jsonl.tmp" "$dir/trace.jsonl"
  mv "$dir/report.json.tmp" "$dir/report.json"
done

echo "claims:"
"$bin/uavmec_compare" --dir "$out" --methods "$(IFS=,; echo "${methods[*]}")" --seeds "$seeds" \
  --episodes "$episodes" --config "$config" --source-config "$source_config" \
  --eval-episodes "$eval_episodes" --eval-seed "$eval_seed" | sed 's/^/  /'
for f in fig3a fig3b fig3c; do
  rsvg-convert -b white -o "$out/$f.png" "$out/$f.svg"
done
wall=$(( $(date +%s) - start ))
log "done in ${wall}s"
echo "done in $(fmt_time $wall) (${wall}s): $out/{claims.md,results.md,results.json}, fig3a/b/c.png"
