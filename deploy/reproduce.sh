#!/usr/bin/env bash
# The paper's comparison (Liu et al., Sec. IV) in one command:
#   deploy/reproduce.sh [--episodes N] [--seeds K] [--methods LIST] [--out DIR] [--config F]
#                       [--jobs J] [--dds]
# Trains every (method, seed) cell, seeds 1..K, in process (bit-identical to a sync run over DDS,
# docs/architecture.md) or with --dds through deploy/run_local.sh; evaluates every learned policy,
# and Random and the Expert, on the same tasks; then uavmec_compare writes into DIR fig3a/b/c.svg
# and .png, results.md, results.json and claims.md (a verdict on each claim C1-C9). results.md
# also says how close each cell and the whole job came to the arithmetic floor (the cells'
# learner_summary.json; the job's floor is its FLOP over the GEMM rate times the cores).
#   --episodes N   training episodes per cell (default 4000, docs/learning.md's budget: 15-20 min
#                  for the five methods x 5 seeds here; 60000 is the paper's budget)
#   --seeds K      seeds per learned method (default 5)
#   --methods L    comma-separated, from the learned methods uavmec_learner --algo accepts and
#                  random, expert (default: every learned method the learner can train, then
#                  random and expert)
#   --out DIR      job folder (default runs/reproduce); DIR/cells/M_sS holds one cell
#   --config F     scenario and settings (default deploy/configs/paper.pbtxt)
#   --jobs J       cells trained at once in process (default: the cores, nproc), each learner then
#                  on nproc / J threads; a learner's result does not depend on its thread count, so
#                  any J gives the same cells bit for bit. Cells of a small batch keep two threads
#                  busy only part of the time, so one thread per cell trains more cells per hour.
#   --dds          train every cell over DDS with deploy/run_local.sh (one cell at a time: a cell
#                  is then five processes)
# Resumes: a cell whose checkpoint has N episodes and whose evaluation is newer is not trained
# again; an interrupted in-process cell continues from its last checkpoint. Binaries come from
# UAVMEC_BIN (default build/bin).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${UAVMEC_BIN:-$here/build/bin}
episodes=4000 seeds=5 methods_arg="" out=$here/runs/reproduce dds=0 jobs=""
config=$here/deploy/configs/paper.pbtxt
eval_episodes=20 eval_seed=2026
# Seconds per training episode of one cell in process on one thread of this 2-core machine, unloaded:
# the ETA's start, scaled by how fast the methods timed in this job ran against their own entry;
# others get "other". Also the order of the cells within a seed (dearest first).
prior_rates="ppo 0.0030 dppoil 0.0035 mappo 0.0032 ddpg 0.0067 maddpg 0.0110 other 0.005"

while [ $# -gt 0 ]; do
  case "$1" in
    --episodes) episodes=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --methods) methods_arg=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --dds) dds=1; shift ;;
    -h|--help) awk 'NR > 1 && /^#/ {sub(/^# ?/, ""); print; next} NR > 1 {exit}' "$0"; exit 0 ;;
    *) echo "reproduce.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
die() { echo "reproduce.sh: $*" >&2; exit 2; }
[[ $episodes =~ ^[1-9][0-9]*$ ]] || die "--episodes must be a positive integer"
[[ $seeds =~ ^[1-9][0-9]*$ ]] || die "--seeds must be a positive integer"
cores=$(nproc)
if [ -z "$jobs" ]; then
  jobs=$cores
  [ $dds = 1 ] && jobs=1
fi
[[ $jobs =~ ^[1-9][0-9]*$ ]] || die "--jobs must be a positive integer"
[ $dds = 1 ] && [ "$jobs" -gt 1 ] && die "--dds trains one cell at a time (each is a learner, its workers and the expert); drop --jobs"
threads=$(( cores / jobs ))
[ "$threads" -ge 1 ] || threads=1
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
# The tables name the config by its path in the repository when it lies in it, so that they read
# the same on every machine.
source_config=$config
[[ $config == "$here/"* ]] && source_config=${config#"$here/"}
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

declare -A running=()  # pid of a cell's background job -> "M S"
on_interrupt() {
  local pid
  for pid in "${!running[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${!running[@]}"; do wait "$pid" 2>/dev/null || true; done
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

# The work left, and the seconds per episode of each method measured so far (one cell's pace: with
# J cells at once each runs at its own pace, J of them side by side).
declare -A todo=() rate=()
cells=()
# Seed-major: after the first round every method has a cell and a measured pace, so partial results
# cover every method and the ETA is right early. Within a seed the dearest method goes first, so
# the job does not end on one long cell while the other cores idle.
by_cost=$(awk -v methods="${learned[*]}" -v priors="$prior_rates" 'BEGIN {
    n = split(priors, p, " ")
    for (i = 1; i < n; i += 2) prior[p[i]] = p[i + 1]
    k = split(methods, m, " ")
    for (i = 1; i <= k; i++) printf "%s %s\n", (m[i] in prior ? prior[m[i]] : prior["other"]), m[i]
  }' | sort -k1,1gr -s | cut -d' ' -f2)
for ((s = 1; s <= seeds; s++)); do
  for m in $by_cost; do
    dir=$out/cells/${m}_s$s
    have=$(trained_episodes "$dir")
    if [ "$have" -ge "$episodes" ]; then left=0; elif [ $dds = 1 ]; then left=$episodes; else left=$((episodes - have)); fi
    todo[$m,$s]=$left
    cells+=("$m $s")
  done
done
eta() {  # eta: seconds until every cell is trained, from the episodes left and the paces, one awk call
  local c m s rest="" rates=""
  for c in "${cells[@]}"; do
    m=${c% *} s=${c#* }
    [ "${todo[$m,$s]}" -gt 0 ] && rest+="$m ${todo[$m,$s]} "
  done
  for m in "${!rate[@]}"; do rates+="$m ${rate[$m]} "; done
  # A method not timed yet runs at its prior, scaled by the timed methods' mean measured/prior. J
  # cells share the cores: the work left over J, but never less than the longest cell left.
  awk -v rest="$rest" -v rates="$rates" -v priors="$prior_rates" -v jobs="$jobs" '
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
      t = 0; longest = 0
      n = split(rest, q, " ")
      for (i = 1; i < n; i += 2) {
        c = q[i + 1] * pace(q[i]); t += c
        if (c > longest) longest = c
      }
      t /= jobs
      printf "%d\n", (t > longest ? t : longest)
    }'
}

# train_cell M S HAVE: trains one cell, whose checkpoint holds HAVE episodes (0 with --dds), to the
# budget and evaluates it (a background job).
train_cell() {
  local m=$1 s=$2 have=$3 dir=$out/cells/${1}_s$2 learner logfile rc
  mkdir -p "$dir"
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
    "$bin/uavmec_learner" --inprocess --quiet --threads "$threads" --resume "$dir" \
      --episodes "$episodes" --out "$dir" > "$dir/learner.log" 2>&1 &
    logfile=$dir/learner.log
  else
    rm -f "$dir/metrics.csv"
    "$bin/uavmec_learner" --inprocess --quiet --threads "$threads" --config "$config" --algo "$m" \
      --seed "$s" --episodes "$episodes" --out "$dir" > "$dir/learner.log" 2>&1 &
    logfile=$dir/learner.log
  fi
  learner=$!
  # SIGTERM makes the learner write its checkpoint and exit, so the job resumes the cell later.
  trap 'kill -TERM $learner 2>/dev/null; wait $learner; exit 143' TERM
  local cell_start
  cell_start=$(date +%s)
  set +e
  wait "$learner"
  rc=$?
  set -e
  trap - TERM
  if [ $rc -ne 0 ]; then
    tail -n 5 "$logfile" >&2
    echo "reproduce.sh: training $m seed $s failed (exit $rc); see $logfile" >&2
    exit 1
  fi
  # The learner exits 0 only once its checkpoint holds the budget; the marker spares a resumed job
  # reading every checkpoint again.
  metrics_episodes "$dir" > "$dir/trained"
  log "trained $m seed $s: $(( $(cat "$dir/trained") - have )) episodes in $(( $(date +%s) - cell_start ))s"
  evaluate "$dir"
}

per_episode() { awk -v t="$1" -v e="$2" 'BEGIN {print t / e}'; }  # per_episode SECONDS EPISODES
n_cells=${#cells[@]} done_cells=0 next=0 trained_now=0 train_start=$(date +%s)
declare -A cell_start=() cell_first=()
progress() {  # one line: cells done, each running cell's episodes, elapsed, ETA
  local pid m s dir now_e parts=""
  for pid in "${!running[@]}"; do
    m=${running[$pid]% *} s=${running[$pid]#* }
    dir=$out/cells/${m}_s$s
    now_e=$(metrics_episodes "$dir")
    # The cell's own pace once it has gone far enough to measure; before that, the method's.
    local spent=$(( $(date +%s) - ${cell_start[$pid]} )) first=${cell_first[$pid]}
    if [ $((now_e - first)) -gt $((episodes / 20)) ] && [ "$spent" -gt 0 ]; then
      rate[$m]=$(per_episode "$spent" "$((now_e - first))")
    fi
    [ "$now_e" -lt "$first" ] && now_e=$first
    todo[$m,$s]=$((episodes - now_e))
    parts+="${parts:+, }$m s$s $now_e/$episodes"
  done
  printf '\r[%d/%d cells done] %s | elapsed %s | ETA %s\033[K' "$done_cells" "$n_cells" "$parts" \
    "$(fmt_time $(( $(date +%s) - start )))" "$(fmt_time "$(eta)")"
}
while [ "$next" -lt "$n_cells" ] || [ ${#running[@]} -gt 0 ]; do
  # Start cells while a slot is free; finished ones only need their evaluation checked.
  while [ "$next" -lt "$n_cells" ] && [ ${#running[@]} -lt "$jobs" ]; do
    c=${cells[$next]} next=$((next + 1))
    m=${c% *} s=${c#* }
    dir=$out/cells/${m}_s$s
    if [ "${todo[$m,$s]}" -eq 0 ]; then
      evaluated "$dir" || evaluate "$dir"
      done_cells=$((done_cells + 1))
      continue
    fi
    [ $is_tty = 0 ] && echo "[$done_cells/$n_cells cells] $m seed $s: training ($episodes episodes)"
    first=0
    [ $dds = 1 ] || first=$(ckpt_episodes "$dir")
    train_cell "$m" "$s" "$first" &
    trained_now=1
    running[$!]="$m $s"
    cell_start[$!]=$(date +%s)
    cell_first[$!]=$first
  done
  [ $is_tty = 1 ] && progress
  sleep 0.5
  for pid in "${!running[@]}"; do
    kill -0 "$pid" 2>/dev/null && continue
    m=${running[$pid]% *} s=${running[$pid]#* }
    set +e
    wait "$pid"
    rc=$?
    set -e
    unset "running[$pid]"
    if [ $rc -ne 0 ]; then
      echo
      for other in "${!running[@]}"; do kill -TERM "$other" 2>/dev/null || true; done
      for other in "${!running[@]}"; do wait "$other" 2>/dev/null || true; done
      die "training $m seed $s failed; the other cells stopped at their checkpoints (the same command resumes)"
    fi
    dir=$out/cells/${m}_s$s
    trained=$(( $(cat "$dir/trained") - ${cell_first[$pid]} ))
    spent=$(( $(date +%s) - ${cell_start[$pid]} ))
    [ "$trained" -gt 0 ] && [ "$spent" -gt 0 ] && rate[$m]=$(per_episode "$spent" "$trained")
    todo[$m,$s]=0
    done_cells=$((done_cells + 1))
    [ $is_tty = 0 ] && echo "[$done_cells/$n_cells cells] $m seed $s: trained and evaluated"
  done
done
[ $is_tty = 1 ] && [ "$n_cells" -gt 0 ] && printf '\r[%d/%d cells done] training finished in %s\033[K\n' \
  "$done_cells" "$n_cells" "$(fmt_time $(( $(date +%s) - start )))"

# The job's training wall time for its floor fraction (results.md): this session's training phase
# added to the sessions before it that trained cells.
if [ $trained_now = 1 ]; then
  prev=$(cat "$out/train_wall_s" 2>/dev/null || echo 0)
  echo $(( prev + $(date +%s) - train_start )) > "$out/train_wall_s"
fi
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
  --eval-episodes "$eval_episodes" --eval-seed "$eval_seed" \
  --train-wall-s "$(cat "$out/train_wall_s" 2>/dev/null || echo 0)" --cores "$cores" | sed 's/^/  /'
for f in fig3a fig3b fig3c; do
  rsvg-convert -b white -o "$out/$f.png" "$out/$f.svg"
done
wall=$(( $(date +%s) - start ))
log "done in ${wall}s"
echo "done in $(fmt_time $wall) (${wall}s): $out/{claims.md,results.md,results.json}, fig3a/b/c.png"
