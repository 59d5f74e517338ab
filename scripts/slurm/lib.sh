# Shared functions of the fmp Slurm scripts (sourced, not run): shard paths, locks, shard state.
# shellcheck shell=bash
# Expects FMP (the fmp binary) and, for the task functions, the variables of RUN_DIR/run.env.

fmp_log() { printf '%s [%s] %s\n' "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "${FMP_LOG_TAG:-fmp-slurm}" "$*" >&2; }
fmp_die() { fmp_log "error: $*"; exit 1; }

# Path of shard i of this run.
fmp_shard_path() { printf '%s/shards/shard-%05d.db' "$RUN_DIR" "$1"; }

# Spec and split of shard i: SPECS[i % n], an entry "path@split" overriding SPLIT.
fmp_shard_spec() {
  local entry=${SPECS[$(($1 % ${#SPECS[@]}))]}
  if [[ $entry == *@* ]]; then printf '%s\t%s\n' "${entry%@*}" "${entry##*@}"; else printf '%s\t%s\n' "$entry" "$SPLIT"; fi
}

# Runs one SQL statement that writes (the fmp CLI only reads). sqlite3 is in scripts/setup.sh.
fmp_sql_write() {
  local db=$1 sql=$2
  if command -v sqlite3 >/dev/null; then
    sqlite3 -bail -cmd '.timeout 30000' "$db" "$sql" >/dev/null
  else
    python3 - "$db" "$sql" <<'EOF'
import sqlite3, sys
c = sqlite3.connect(sys.argv[1], timeout=30)
c.executescript(sys.argv[2])
c.close()
EOF
  fi
}

# Marks runs left 'running' in a shard as 'interrupted'. Only safe while holding the shard's
# lock: then no process of this run writes it, so a 'running' row belongs to a killed process.
fmp_mark_interrupted() {
  local db=$1 why=${2:-its process was gone when the task restarted}
  [[ -s $db ]] || return 0
  local n
  n=$("$FMP" -q db query "$db" "SELECT count(*) FROM runs WHERE status = 'running'" --csv | tail -n 1) || n=0
  ((n > 0)) || return 0
  fmp_log "marking $n run(s) left 'running' in $db as interrupted ($why)"
  "$FMP" -q db runs "$db" --end-running "scripts/slurm: $why" >/dev/null
}

# Prints "running generate_done scenes problems problems_without_trajectory trajectories runs failed".
fmp_shard_counts() {
  "$FMP" -q db query "$1" "SELECT
      (SELECT count(*) FROM runs WHERE status = 'running'),
      (SELECT count(*) FROM runs WHERE kind = 'generate' AND status = 'done'),
      (SELECT count(DISTINCT scene_index) FROM scenes),
      (SELECT count(*) FROM problems),
      (SELECT count(*) FROM problems p WHERE NOT EXISTS (SELECT 1 FROM trajectories t WHERE t.problem_id = p.id)),
      (SELECT count(*) FROM trajectories),
      (SELECT count(*) FROM runs),
      (SELECT count(*) FROM runs WHERE status = 'failed')" --csv | tail -n 1 | tr ',' ' '
}

# State of a shard: prints "complete" or "incomplete: <reason>" and returns 0 / 1.
# stage "generate" checks the generate part only; "expert" (the default) also the trajectories.
fmp_shard_state() {
  local db=$1 scenes=$2 stage=${3:-expert} counts
  if [[ ! -s $db ]]; then echo "incomplete: missing (its generate task never wrote it)"; return 1; fi
  if ! counts=$(fmp_shard_counts "$db" 2>&1); then echo "incomplete: unreadable: ${counts//$'\n'/ }"; return 1; fi
  local running gen_done nscenes nproblems pending ntraj failed
  read -r running gen_done nscenes nproblems pending ntraj _ failed <<<"$counts"
  if ((running > 0)); then echo "incomplete: $running run(s) still 'running' (a task is writing it, or was killed and not rerun)"; return 1; fi
  if ((gen_done == 0)); then echo "incomplete: no finished generate run ($failed failed run(s); see the task's log)"; return 1; fi
  if ((nscenes < scenes)); then echo "incomplete: $nscenes of $scenes scenes"; return 1; fi
  if ((nproblems == 0)); then echo "incomplete: no problems"; return 1; fi
  if [[ $stage == expert ]] && ((pending > 0)); then
    echo "incomplete: $pending of $nproblems problems have no expert trajectory"; return 1
  fi
  echo "complete: $nscenes scenes, $nproblems problems, $ntraj trajectories"
}

# --- array-task side ------------------------------------------------------------------------
# A task holds an exclusive flock on shard.lock while it runs, so a requeued task, a straggler
# and an expert task that completes its own shard never write one shard at once.

FMP_CHILD=
FMP_SIGNAL=
fmp_on_signal() {
  FMP_SIGNAL=$1
  fmp_log "got SIG$1; stopping fmp (pid ${FMP_CHILD:-none})"
  [[ -n $FMP_CHILD ]] && kill -TERM "$FMP_CHILD" 2>/dev/null
  return 0
}

# Runs a command (fmp) in the background so that signal traps fire while it runs; returns its
# exit status. The lock descriptor 9 is closed in the child so that only this shell holds it.
fmp_run_child() {
  local rc=0
  fmp_log "run: $*"
  "$@" 9>&- &
  FMP_CHILD=$!
  while true; do
    rc=0
    wait "$FMP_CHILD" || rc=$?
    kill -0 "$FMP_CHILD" 2>/dev/null || break  # wait returned for a trapped signal: wait again
  done
  FMP_CHILD=
  return "$rc"
}

# After fmp stopped on a signal: mark its run interrupted; on the time-limit warning (USR1)
# requeue this task so that its rerun resumes the shard.
fmp_after_signal() {
  local shard=$1
  fmp_mark_interrupted "$shard" "fmp stopped on SIG$FMP_SIGNAL"
  if [[ $FMP_SIGNAL == USR1 ]]; then
    local restarts=${SLURM_RESTART_COUNT:-0}
    if ((restarts < MAX_SELF_REQUEUES)); then
      fmp_log "time limit near: requeueing ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} (restart $((restarts + 1)) of $MAX_SELF_REQUEUES)"
      scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}" || fmp_log "scontrol requeue failed"
    else
      fmp_log "time limit near and $restarts self-requeues used: giving up (resubmit to resume)"
    fi
  fi
  exit 143
}

fmp_generate_shard() {
  local i=$1 shard spec split
  shard=$(fmp_shard_path "$i")
  IFS=$'\t' read -r spec split < <(fmp_shard_spec "$i")
  # shellcheck disable=SC2086  # GENERATE_ARGS is a list of words by design
  fmp_run_child "$FMP" generate --spec "$spec" --split "$split" --scenes "$SCENES_PER_SHARD" \
    --problems-per-scene "$PROBLEMS_PER_SCENE" --seed "$((SEED + i))" --out "$shard" $GENERATE_ARGS
}

# Body of array task i of stage "generate" or "expert".
fmp_array_task() {
  local stage=$1 i=$2 shard state rc=0
  shard=$(fmp_shard_path "$i")
  FMP_LOG_TAG="$stage task $i${SLURM_RESTART_COUNT:+ restart $SLURM_RESTART_COUNT}"
  export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
  trap 'fmp_on_signal TERM' TERM
  trap 'fmp_on_signal INT' INT
  trap 'fmp_on_signal USR1' USR1
  mkdir -p "$RUN_DIR/shards"
  exec 9>"$shard.lock"
  fmp_log "waiting for the lock of $shard"
  flock 9 || fmp_die "cannot lock $shard.lock"
  fmp_mark_interrupted "$shard"

  if state=$(fmp_shard_state "$shard" "$SCENES_PER_SHARD" generate); then
    fmp_log "generate part $state"
  else
    fmp_log "generate part $state: generating (resumes what is there)"
    fmp_generate_shard "$i" || rc=$?
    [[ -n $FMP_SIGNAL ]] && fmp_after_signal "$shard"
    ((rc == 0)) || fmp_die "fmp generate exited with $rc"
  fi
  if [[ $stage == expert ]] && state=$(fmp_shard_state "$shard" "$SCENES_PER_SHARD" expert); then
    fmp_log "expert part $state: nothing to do"
  elif [[ $stage == expert ]]; then
    # shellcheck disable=SC2086
    fmp_run_child "$FMP" expert --db "$shard" --workers "$EXPERT_WORKERS" $EXPERT_ARGS || rc=$?
    [[ -n $FMP_SIGNAL ]] && fmp_after_signal "$shard"
    ((rc == 0)) || fmp_die "fmp expert exited with $rc"
  fi
  state=$(fmp_shard_state "$shard" "$SCENES_PER_SHARD" "$stage") || fmp_die "$shard: $state after the task"
  fmp_log "$shard: $state"
}
