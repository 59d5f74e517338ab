#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine (own munged, slurmctld, slurmd on localhost, in
# a temp dir) that runs a tiny dataset job through scripts/slurm/submit.sh and checks the result,
# with two faults: one expert task cancelled mid-run and requeued, another sent the time-limit
# warning (it requeues itself). It stops everything it started, also on failure or timeout.
# Usage: scripts/slurm/local_cluster.sh --fmp PATH [--tasks 4] [--scenes 2] [--problems 3]
#          [--no-fault] [--timeout SECONDS] [--keep] [--no-install]
#        scripts/slurm/local_cluster.sh --fmp PATH -- COMMAND...   (start the cluster, run
#          COMMAND with SLURM_CONF set, stop; e.g. to time jobs by hand)
# Needs root (slurmd starts jobs as their users) and Debian's slurm-wlm and munge, which it
# installs with apt-get unless --no-install. Exit 77 (CTest: skipped) when it cannot run here.
set -euo pipefail
SLURM_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=lib.sh
source "$SLURM_DIR/lib.sh"
FMP_LOG_TAG=local-cluster

FMP=
TASKS=4
SCENES=2
PROBLEMS=3
FAULT=1
TIMEOUT=900
KEEP=0
INSTALL=1
COMMAND=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --fmp) FMP=$2; shift 2 ;;
    --tasks) TASKS=$2; shift 2 ;;
    --scenes) SCENES=$2; shift 2 ;;
    --problems) PROBLEMS=$2; shift 2 ;;
    --no-fault) FAULT=0; shift ;;
    --timeout) TIMEOUT=$2; shift 2 ;;
    --keep) KEEP=1; shift ;;
    --no-install) INSTALL=0; shift ;;
    --) shift; COMMAND=("$@"); break ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) fmp_die "unknown argument '$1' (see --help)" ;;
  esac
done
[[ -x $FMP ]] || fmp_die "--fmp '$FMP' is not an executable"
FMP=$(realpath "$FMP")
skip() { fmp_log "SKIPPED: $*"; exit 77; }
[[ $(id -u) -eq 0 ]] || skip "needs root (slurmd launches jobs as their users)"
T0=$(date +%s.%N)
elapsed() { awk -v a="$T0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

# --- packages ----------------------------------------------------------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  ((INSTALL)) || skip "slurm-wlm/munge not installed (and --no-install)"
  command -v apt-get >/dev/null || skip "slurm-wlm/munge not installed and no apt-get"
  fmp_log "installing slurm-wlm and munge"
  apt-get update -q >/dev/null || skip "apt-get update failed (offline?)"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends slurm-wlm munge >/dev/null ||
    skip "apt-get install slurm-wlm munge failed"
fi
for tool in sbatch squeue scontrol scancel sinfo munge flock sqlite3 ss; do
  command -v "$tool" >/dev/null || fmp_die "'$tool' not found"
done

# --- cluster in a temp dir; every process it starts carries FMP_LOCAL_CLUSTER=$WORK ------------
WORK=$(mktemp -d /tmp/fmp-local-cluster.XXXXXX)
chmod 755 "$WORK"  # munged's socket dir must be reachable by everyone
export FMP_LOCAL_CLUSTER=$WORK
export SLURM_CONF=$WORK/etc/slurm.conf
DAEMON_PIDS=()
FAILED=1

tagged_pids() {  # processes whose environment holds FMP_LOCAL_CLUSTER=$WORK (daemons, jobs, steps)
  local p
  for p in /proc/[0-9]*; do
    p=${p#/proc/}
    [[ $p == "$$" || $p == "$BASHPID" ]] && continue
    { tr '\0' '\n' <"/proc/$p/environ"; } 2>/dev/null | grep -qxF "FMP_LOCAL_CLUSTER=$WORK" && echo "$p"
  done
  return 0
}

cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  set +e
  [[ -n ${WATCHDOG:-} ]] && kill "$WATCHDOG" 2>/dev/null
  if [[ -f $SLURM_CONF ]] && kill -0 "${DAEMON_PIDS[1]:-0}" 2>/dev/null; then
    scancel --full --quiet -u "$(id -un)" 2>/dev/null
    for _ in $(seq 1 20); do [[ -z $(squeue -h 2>/dev/null) ]] && break; sleep 0.5; done
  fi
  if ((FAILED)) && [[ -d $WORK/log ]]; then
    fmp_log "FAILED after $(elapsed) s; last lines of the logs:"
    for f in "$WORK"/log/*.log "$WORK"/run/logs/*.out; do
      [[ -f $f ]] && { echo "== $f"; tail -n 15 "$f"; }
    done >&2
  fi
  local pids p
  for p in "${DAEMON_PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for _ in $(seq 1 20); do
    pids=$(tagged_pids)
    [[ -z $pids ]] && break
    # shellcheck disable=SC2086  # a list of pids
    [[ $_ -eq 10 ]] && fmp_log "terminating leftover processes: ${pids//$'\n'/ }" && kill -TERM $pids 2>/dev/null
    sleep 0.5
  done
  pids=$(tagged_pids)
  # shellcheck disable=SC2086
  [[ -n $pids ]] && { fmp_log "killing leftover processes: ${pids//$'\n'/ }"; kill -KILL $pids 2>/dev/null; }
  if ((KEEP)); then fmp_log "kept $WORK"; else rm -rf "$WORK"; fi
  fmp_log "cluster stopped; total $(elapsed) s; exit $rc"
  exit "$rc"
}
trap cleanup EXIT
trap 'fmp_log "interrupted"; exit 130' INT
trap 'fmp_log "terminated (timeout?)"; exit 124' TERM
# A watchdog so that no wait below can hang past --timeout; cleanup still runs.
(
  trap 'kill "$sleeper" 2>/dev/null; exit 0' TERM
  sleep "$TIMEOUT" & sleeper=$!
  wait "$sleeper" && { echo "local_cluster.sh: timeout after $TIMEOUT s" >&2; kill -TERM $$; }
) 9>&- &
WATCHDOG=$!

free_port() {
  local p
  for _ in $(seq 1 200); do
    p=$((20000 + RANDOM % 30000))
    ss -Htan "sport = :$p" 2>/dev/null | grep -q . || { echo "$p"; return 0; }
  done
  fmp_die "no free TCP port found"
}
mkdir -p "$WORK"/{etc,munge,sock,spool/ctld,spool/d,log}
chmod 700 "$WORK/munge"
chmod 755 "$WORK/sock"
dd if=/dev/urandom of="$WORK/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$WORK/munge/munge.key"
HOST=$(hostname -s)
CPUS=$(nproc)
MEM_MB=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
CTLD_PORT=$(free_port)
SLURMD_PORT=$(free_port)
while [[ $SLURMD_PORT == "$CTLD_PORT" ]]; do SLURMD_PORT=$(free_port); done
cat >"$SLURM_CONF" <<EOF
# Single-node Slurm for scripts/slurm/local_cluster.sh (no cgroups, no accounting database).
ClusterName=fmplocal
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
AuthType=auth/munge
CredType=cred/munge
# cred_expire also delays a requeued job's restart (default 120 s).
AuthInfo=socket=$WORK/sock/munge.socket,cred_expire=10
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$WORK/spool/ctld
SlurmdSpoolDir=$WORK/spool/d
SlurmctldPidFile=$WORK/sock/slurmctld.pid
SlurmdPidFile=$WORK/sock/slurmd.pid
SlurmctldLogFile=$WORK/log/slurmctld.log
SlurmdLogFile=$WORK/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmdParameters=config_overrides
MinJobAge=3600
KillWait=10
InactiveLimit=0
JobRequeue=1
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=fmp Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF

fmp_log "starting munged, slurmctld, slurmd in $WORK (ports $CTLD_PORT, $SLURMD_PORT; $CPUS CPUs)"
munged -F --socket="$WORK/sock/munge.socket" --key-file="$WORK/munge/munge.key" \
  --pid-file="$WORK/sock/munged.pid" --seed-file="$WORK/munge/seed" --log-file="$WORK/log/munged.log" \
  >"$WORK/log/munged.stderr" 2>&1 9>&- &
DAEMON_PIDS+=($!)
for _ in $(seq 1 50); do [[ -S $WORK/sock/munge.socket ]] && break; sleep 0.1; done
munge -S "$WORK/sock/munge.socket" -n | unmunge -S "$WORK/sock/munge.socket" >/dev/null || fmp_die "munged does not answer"
slurmctld -D -i -f "$SLURM_CONF" >"$WORK/log/slurmctld.stderr" 2>&1 9>&- &
DAEMON_PIDS+=($!)
sleep 1
slurmd -D -f "$SLURM_CONF" -N "$HOST" >"$WORK/log/slurmd.stderr" 2>&1 9>&- &
DAEMON_PIDS+=($!)
for _ in $(seq 1 120); do
  state=$(sinfo -h -N -o %T 2>/dev/null || true)
  [[ $state == idle ]] && break
  for p in "${DAEMON_PIDS[@]}"; do kill -0 "$p" 2>/dev/null || fmp_die "a Slurm daemon exited (see $WORK/log)"; done
  sleep 0.5
done
[[ $state == idle ]] || fmp_die "node not idle after 60 s (state '$state')"
fmp_log "cluster up after $(elapsed) s"

if ((${#COMMAND[@]} > 0)); then
  rc=0
  "${COMMAND[@]}" 9>&- || rc=$?
  FAILED=$((rc != 0))
  exit "$rc"
fi

# --- the test ------------------------------------------------------------------------------------
check() { if eval "$2"; then fmp_log "ok: $1"; else fmp_die "check failed: $1 ($2)"; fi; }
q() { "$FMP" -q db query "$1" "$2" --csv | tail -n 1; }
wait_until() {  # wait_until SECONDS DESCRIPTION COMMAND...
  local limit=$1 what=$2 end
  shift 2
  end=$(($(date +%s) + limit))
  until "$@"; do
    (($(date +%s) < end)) || fmp_die "timed out after $limit s waiting for $what"
    sleep 0.1
  done
}
RUN=$WORK/run
RUN_DIR=$RUN  # for fmp_shard_path
T_SUBMIT=$(date +%s.%N)
"$SLURM_DIR/submit.sh" --fmp "$FMP" --run-dir "$RUN" --tasks "$TASKS" --scenes "$SCENES" --problems "$PROBLEMS" \
  --workers 1 --seed 7000 --specs "scenes/specs/tabletop_clutter.json scenes/specs/boxes_on_floor.json" \
  --generate-time 00:10:00 --expert-time 00:10:00 --merge-time 00:10:00 \
  --expert-args "--planner bitstar --plan-time 1.5"
# BIT* (anytime, OMPL's default objective) plans for its whole --plan-time, so each problem takes
# at least 1.5 s however fast the machine: on an idle machine plain RRT-Connect tasks finished
# before one could be caught mid-run, and with 0.5 s (and the faster expert v2 optimiser) the
# other tasks finished while fault 1 waited for its cancellation.
source "$RUN/jobs.env"

MID_RUN_LEFT=1  # mid_run needs at least this many problems still without a row
mid_run() {  # mid_run TASK...: sets victim/t/p to the first expert task that is RUNNING with some but not all rows
  local i n
  for i in "$@"; do
    [[ $(squeue -h -j "${EXPERT_JOB}_$i" -o %T 2>/dev/null) == RUNNING ]] || continue
    n=$(q "$(fmp_shard_path "$i")" "SELECT (SELECT count(*) FROM trajectories) || ' ' || (SELECT count(*) FROM problems)" 2>/dev/null) || continue
    read -r t p <<<"$n"
    ((t >= 1 && t <= p - MID_RUN_LEFT)) && { victim=$i; return 0; }
  done
  [[ -n $(squeue -h -j "$GENERATE_JOB,$EXPERT_JOB" 2>/dev/null) ]] ||
    fmp_die "every expert task finished before one could be caught mid-run (use more --problems)"
  return 1
}
job_state() { scontrol show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }
if ((FAULT)); then
  # Fault 1 (the issue's case): scancel an expert task that has stored some but not all of its
  # trajectories, then requeue it by hand; its rerun must resume the shard.
  all_tasks=$(seq 0 $((TASKS - 1)))
  # shellcheck disable=SC2086  # task lists
  wait_until 400 "an expert task mid-run" mid_run $all_tasks
  victim1=$victim
  fmp_log "fault 1: scancel ${EXPERT_JOB}_$victim1 with $t of $p trajectories stored"
  scancel "${EXPERT_JOB}_$victim1"
  cancelled() { [[ $(job_state "${EXPERT_JOB}_$victim1") == CANCELLED ]]; }
  wait_until 60 "the task to be cancelled" cancelled
  fmp_log "fault 1: requeue ${EXPERT_JOB}_$victim1 (rows now: $(q "$(fmp_shard_path "$victim1")" "SELECT count(*) FROM trajectories"))"
  scontrol requeue "${EXPERT_JOB}_$victim1"
  # Fault 2 (a time limit): the USR1 warning that sbatch --signal=B:USR1@WARN_SECONDS sends
  # before a task's limit; the task stops fmp, marks its run interrupted and requeues itself.
  others=$(seq 0 $((TASKS - 1)) | grep -vx "$victim1" || true)
  victim2=
  if [[ -n $others ]]; then
    # The warning takes about a second to reach fmp: a task on its last problem can finish first
    # and leave nothing to interrupt, so the victim must have two or more problems to go.
    MID_RUN_LEFT=2
    # shellcheck disable=SC2086
    wait_until 400 "another expert task mid-run" mid_run $others
    victim2=$victim
    fmp_log "fault 2: time-limit warning (USR1) to ${EXPERT_JOB}_$victim2 with $t of $p trajectories stored"
    scancel --batch --signal=USR1 "${EXPERT_JOB}_$victim2"
  fi
fi

queue_empty() { [[ -z $(squeue -h 2>/dev/null) ]]; }
wait_until 600 "all jobs to finish" queue_empty
T_DONE=$(date +%s.%N)
source "$RUN/jobs.env"  # the merge job may have resubmitted itself (last MERGE_JOB wins)
cat "$RUN"/logs/merge-*.out

DS=$RUN/dataset.db
check "dataset written" "[[ -s $DS ]]"
check "fmp db check clean" "'$FMP' db check '$DS' >/dev/null"
sum() { local total=0 i; for ((i = 0; i < TASKS; ++i)); do total=$((total + $(q "$(fmp_shard_path "$i")" "$1"))); done; echo "$total"; }
for table in scenes problems trajectories; do
  shards_n=$(sum "SELECT count(*) FROM $table")
  ds_n=$(q "$DS" "SELECT count(*) FROM $table")
  check "$table: dataset $ds_n = sum of shards $shards_n" "((ds_n == shards_n))"
done
check "scenes = tasks x scenes ($((TASKS * SCENES)))" "(($(q "$DS" "SELECT count(*) FROM scenes") == TASKS * SCENES))"
check "one expert trajectory per problem" \
  "(($(q "$DS" "SELECT count(*) FROM problems p WHERE (SELECT count(*) FROM trajectories t WHERE t.problem_id = p.id) != 1") == 0))"
check "runs: dataset = shards + merge runs" \
  "(($(q "$DS" "SELECT count(*) FROM runs WHERE kind != 'merge'") == $(sum "SELECT count(*) FROM runs")))"
check "no duplicate scenes" "(($(q "$DS" "SELECT count(*) FROM (SELECT 1 FROM scenes GROUP BY spec_id, seed, scene_index HAVING count(*) > 1)") == 0))"
check "no duplicate problems" "(($(q "$DS" "SELECT count(*) FROM (SELECT 1 FROM problems GROUP BY scene_id, problem_index HAVING count(*) > 1)") == 0))"
check "no duplicate trajectories" "(($(q "$DS" "SELECT count(*) FROM (SELECT 1 FROM trajectories GROUP BY problem_id, planner, config_hash HAVING count(*) > 1)") == 0))"
check "no run left 'running'" "(($(q "$DS" "SELECT count(*) FROM runs WHERE status = 'running'") == 0))"
if ((FAULT)); then
  for v in $victim1 $victim2; do
    vshard=$(fmp_shard_path "$v")
    check "fault shard $v: its stopped expert run is recorded as interrupted" \
      "(($(q "$vshard" "SELECT count(*) FROM runs WHERE kind = 'expert' AND status = 'interrupted'") >= 1))"
    check "fault shard $v: a later expert run finished it" \
      "(($(q "$vshard" "SELECT count(*) FROM runs WHERE kind = 'expert' AND status = 'done'") >= 1))"
    check "fault task $v: Slurm restarted it" \
      "(($(scontrol show job "${EXPERT_JOB}_$v" | grep -o 'Restarts=[0-9]*' | cut -d= -f2) >= 1))"
  done
fi

# Idempotent merge: merging the same shards again leaves the dataset byte-identical, and fmp db
# merge itself (asked directly, on a copy) skips every shard as already merged.
shards=()
for ((i = 0; i < TASKS; ++i)); do shards+=("$(fmp_shard_path "$i")"); done
before=$(sha256sum <"$DS")
"$SLURM_DIR/merge_shards.sh" --fmp "$FMP" --out "$DS" --scenes "$SCENES" "${shards[@]}" >"$WORK/remerge.txt"
check "second merge leaves the dataset byte-identical" "[[ \$(sha256sum <'$DS') == '$before' ]]"
cp "$DS" "$WORK/copy.db"
"$FMP" db merge "$WORK/copy.db" "${shards[@]}" >"$WORK/direct.txt"
check "fmp db merge again: all shards already merged" "grep -q 'merged 0 shard(s), skipped $TASKS ($TASKS already merged)' '$WORK/direct.txt'"
check "fmp db merge again: no new trajectories" "(($(q "$WORK/copy.db" "SELECT count(*) FROM trajectories") == $(q "$DS" "SELECT count(*) FROM trajectories")))"

# An incomplete shard is reported, not silently dropped: drop one trajectory from a copy.
cp "$(fmp_shard_path 0)" "$WORK/broken.db"
fmp_sql_write "$WORK/broken.db" "DELETE FROM trajectories WHERE id = (SELECT max(id) FROM trajectories);"
rc=0
"$SLURM_DIR/merge_shards.sh" --fmp "$FMP" --out "$WORK/partial.db" --scenes "$SCENES" --incomplete fail \
  "$WORK/broken.db" "$(fmp_shard_path 1)" >"$WORK/partial.txt" || rc=$?
cat "$WORK/partial.txt"
check "incomplete shard: --incomplete fail exits 1 and writes nothing" "((rc == 1)) && [[ ! -e '$WORK/partial.db' ]]"
check "incomplete shard: named with its reason" "grep -q 'broken.db: incomplete: 1 of .* problems have no expert trajectory' '$WORK/partial.txt'"
rc=0
"$SLURM_DIR/merge_shards.sh" --fmp "$FMP" --out "$WORK/partial.db" --scenes "$SCENES" \
  "$WORK/broken.db" "$(fmp_shard_path 1)" >"$WORK/partial.txt" || rc=$?
check "incomplete shard: --incomplete skip merges the rest and exits 1" \
  "((rc == 1)) && (($(q "$WORK/partial.db" "SELECT count(*) FROM scenes") == SCENES))"

merge_line=$(grep -h 'rows/s' "$RUN"/logs/merge-*.out | tail -n 1)
gen_traj=$(q "$DS" "SELECT count(*) FROM trajectories")
awk -v a="$T_SUBMIT" -v b="$T_DONE" -v n="$gen_traj" -v t="$TASKS" -v s="$SCENES" -v p="$PROBLEMS" 'BEGIN {
  printf "local-cluster run: %d tasks x %d scenes x %d problems -> %d trajectories; submit to last job done %.1f s (%.3f trajectories/s)\n",
         t, s, p, n, b - a, n / (b - a) }'
echo "merge: $merge_line"
FAILED=0
fmp_log "PASSED in $(elapsed) s"
