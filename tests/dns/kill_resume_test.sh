#!/usr/bin/env bash
# Crash-safe runs: run-dns killed with SIGKILL at random moments (mid-step, mid-checkpoint write, mid-
# snapshot), resumed each time from its last checkpoint, ends bit-identical to an uninterrupted run; a full
# output file system (a file-size limit) fails with one line, exit 2, and leaves the previous checkpoint
# readable. Scenes: a fluid channel with a checkpoint every step, the bundled resting bed (a dry particle
# scene) with a checkpoint every 100 steps, and two spheres settling in a channel flow (coupled) with one
# every step.
# usage: kill_resume_test.sh BUILD_DIR SOURCE_DIR [KILLS_PER_SCENE]
# Mutations this catches: a checkpoint renamed into place before it is complete (the resume reads a torn
# file), a restart that does not restore the series or the contact history (the end state differs), a
# temporary that survives the kill and is never cleaned (counted below), a coupled restart that does not
# restore the coupling's inner-fluid integrals (tried: the coupled chains differ from the first resumed step).
set -u
build=$1 src=$2 kills=${3:-20}
dns=$build/dns/run-dns
source "$src/tests/cli_lib.sh"
seed=${KILL_TEST_SEED:-$(date +%s)}
RANDOM=$seed
echo "kill_resume_test: seed $seed, $kills kills per scene"

sed -e 's/cells = \[4, 32, 4\]/cells = [16, 32, 16]/' -e 's/^end_time_s = .*/max_steps = 400/' \
  -e 's/snapshot_every = 200/snapshot_every = 100\ncheckpoint_every = 1\nprogress_every = 0/' \
  "$src/datasets/scenes/couette.toml" >"$tmp/fluid.toml"
sed -e 's/max_steps = 10000/max_steps = 20000/' -e 's/checkpoint_every = 5000/checkpoint_every = 100/' \
  -e 's/snapshot_every = 5000/snapshot_every = 2000/' "$src/datasets/scenes/bed_reduced_rest.toml" >"$tmp/dem.toml"
cp "$src/datasets/scenes/bed_reduced.h5" "$tmp/bed_reduced.h5"
# Particles in a flow (the coupled engine, one checkpoint format with fields, particles and /coupling):
# two spheres of d_p = 8 lambda settling through a channel flow towards the bottom wall (the film keeps
# them apart within the run: /dem's contact datasets are empty, which h5diff reports as not comparable).
cat >"$tmp/coupled.toml" <<'SCENE'
name = "coupled_kill"
[domain]
cells = [16, 24, 16]
spacing_m = 1e-4
boundaries = ["periodic", "wall", "periodic"]
[fluid]
density_kg_m3 = 1000
viscosity_pa_s = 0.03
[driving]
body_force_n_m3 = 2000
[time]
dt_s = 2e-4
max_steps = 150
[particles]
spheres = [[8e-4, 0.45e-3, 8e-4, 4e-4, 2500], [8e-4, 1.5e-3, 8e-4, 4e-4, 2500]]
[output]
series_every = 1
snapshot_every = 50
checkpoint_every = 1
progress_every = 0
SCENE

# kill_chain SCENE DIR N: runs SCENE into DIR, killing it N times at random moments (0.05 to 0.95 s after
# each start) and resuming from DIR/checkpoint.h5, then lets the last resume finish. Echoes the kills.
kill_chain() {
  local scene=$1 dir=$2 n=$3 done_kills=0 pid rc delay
  while true; do
    local args=("$scene" --out "$dir")
    [ -e "$dir/checkpoint.h5" ] && args+=(--restart "$dir/checkpoint.h5")
    "$dns" "${args[@]}" >"$tmp/chain.out" 2>"$tmp/chain.err" &
    pid=$!
    if [ "$done_kills" -lt "$n" ]; then
      delay=$(printf '0.%02d' $((5 + RANDOM % 90)))
      sleep "$delay"
      if kill -KILL "$pid" 2>/dev/null; then done_kills=$((done_kills + 1)); fi
      wait "$pid" 2>/dev/null
      continue
    fi
    wait "$pid"
    rc=$?
    [ "$rc" = 0 ] || { echo "final resume exited $rc: $(cat "$tmp/chain.err")"; return 1; }
    echo "$done_kills"
    return 0
  done
}

for kind in fluid dem coupled; do
  run "$dns" "$tmp/$kind.toml" --out "$tmp/${kind}_ref"
  check "$kind: uninterrupted run" rc 0
  half=$((kills / 2))
  for chain in a b; do
    n=$(kill_chain "$tmp/$kind.toml" "$tmp/${kind}_$chain" "$half")
    check "$kind chain $chain: resumed to the end after $half kills" test "$n" = "$half"
    case $kind in
      fluid) objects=(/u /v /w /p /series /snapshots) ;;
      dem) objects=(/particles /dem /series /snapshots) ;;
      coupled) objects=(/u /v /w /p /particles /dem /coupling /series /snapshots) ;;
    esac
    for o in "${objects[@]}"; do
      check "$kind chain $chain: $o bit-identical to the uninterrupted run" \
        h5diff "$tmp/${kind}_ref/checkpoint.h5" "$tmp/${kind}_$chain/checkpoint.h5" "$o" "$o"
    done
    check "$kind chain $chain: series.h5 identical" h5diff "$tmp/${kind}_ref/series.h5" "$tmp/${kind}_$chain/series.h5"
    left=$(find "$tmp/${kind}_$chain" -name '.*.tmp-*' | wc -l)
    check "$kind chain $chain: no temporaries left ($left)" test "$left" = 0
  done
done

# A full file system: the run's directory on a 300 kB tmpfs holding one 270 kB checkpoint, restarted; the
# next checkpoint does not fit. One line, exit 2; the previous checkpoint stays readable and unchanged, no
# temporary is left. (A file-size limit cannot stand in: MPI_Init's own shared-memory files exceed it.)
# tmpfs needs root or a user namespace; where neither works the check is skipped, saying so.
full=$tmp/full
mkdir -p "$full"
mounted=0
if mount -t tmpfs -o size=300k tmpfs "$full" 2>/dev/null; then
  mounted=1
  trap 'umount "$full" 2>/dev/null; rm -rf "$tmp"' EXIT
  in_full() { "$@"; }
elif unshare -rm true 2>/dev/null; then
  mounted=2
  in_full() { unshare -rm bash -c 'mount -t tmpfs -o size=300k tmpfs "$0" && cp "$1" "$0/checkpoint.h5" && shift 2 && "$@"; rc=$?; cmp -s "$0/checkpoint.h5" "$1" && echo same >&3; exit $rc' "$full" "$tmp/fluid_ref/checkpoint.h5" "$@"; }
fi
if [ "$mounted" = 0 ]; then
  echo "kill_resume_test: full-disk check skipped (no tmpfs mount: not root and no user namespaces)"
else
  sed 's/max_steps = 400/max_steps = 410/' "$tmp/fluid.toml" >"$tmp/more.toml"
  [ "$mounted" = 1 ] && cp "$tmp/fluid_ref/checkpoint.h5" "$full/checkpoint.h5"
  in_full "$dns" "$tmp/more.toml" --out "$full" --restart "$full/checkpoint.h5" >"$tmp/out" 2>"$tmp/err" 3>"$tmp/same"
  echo $? >"$tmp/rc"
  check "full disk: exit 2" rc 2
  check "full disk: one line" one_line_err
  check "full disk: says it cannot be written" err_has "cannot be written"
  if [ "$mounted" = 1 ]; then
    check "full disk: previous checkpoint unchanged" cmp -s "$tmp/fluid_ref/checkpoint.h5" "$full/checkpoint.h5"
    check "full disk: previous checkpoint readable" bash -c "h5ls \"$full/checkpoint.h5\" >/dev/null"
    check "full disk: no temporary left" test "$(find "$full" -name '.*.tmp-*' | wc -l)" = 0
  else
    check "full disk: previous checkpoint unchanged" grep -q same "$tmp/same"
  fi
fi

finish kill_resume_test
