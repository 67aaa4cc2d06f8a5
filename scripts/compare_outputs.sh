#!/usr/bin/env bash
# Byte comparison of a build's outputs with a reference binary (a release), on small runs and
# traces covering both presets, every replay mechanism, both tasks, both bodies, every
# integrator, --record-trajectory / --record-activity, wall.network=running and sample mode with
# trial.reset=all. Every output file is compared with cmp but manifest.json and provenance.json
# (they record the version and git revision), and parts/*.csv are compared without their first
# line (the hash of that provenance); trial tables on the reference's columns (later releases
# append columns: goal_x, goal_y after 0.4.0), and the ownership marker is not compared. HDF5
# files (trace.h5, activity .h5) are compared value for value (scripts/h5_same.py): their bytes differ between two runs of the same binary (the
# manifest attribute's wall time, the library's object layout).
#   usage: scripts/compare_outputs.sh NEW_BINARY REF_BINARY [REF_DATA_DIR] [WORK_DIR]
# Exits 1 if any file differs or is missing on either side.
set -uo pipefail
new=$1 ref=$2 refdata=${3:-} work=${4:-$(mktemp -d)}
src=$(cd "$(dirname "$0")/.." && pwd)
traj=$src/validation/trajectories
mkdir -p "$work"
fail=0 n=0

# run NAME ARGS...: both binaries with the same arguments into $work/{new,ref}/NAME.
run() {
  local name=$1; shift
  rm -rf "$work/new/$name" "$work/ref/$name"
  "$new" "$@" --out "$work/new/$name" >"$work/$name.new.log" 2>&1; local a=$?
  REVREPLAY_DATA=${refdata:-${REVREPLAY_DATA:-}} "$ref" "$@" --out "$work/ref/$name" >"$work/$name.ref.log" 2>&1; local b=$?
  n=$((n + 1))
  if [ $a != $b ]; then echo "DIFF $name: exit $a (new) vs $b (ref)"; fail=1; return; fi
  local files f bad=0
  files=$( (cd "$work/new/$name" 2>/dev/null && find . -type f; cd "$work/ref/$name" 2>/dev/null && find . -type f) | grep -vE '(manifest|provenance|\.revreplay-output).json$' | sort -u)
  for f in $files; do
    if [[ $f == ./parts/* || $f == */trials.csv || $f == */trials_all.csv ]]; then
      # Parts: the first line is the hash of the provenance (version, revision). Trial tables:
      # columns appended since the reference (goal_x, goal_y after 0.4.0) are left out, and the
      # reference's columns must be the new table's leading columns, byte for byte.
      local skip=1; [[ $f == ./parts/* ]] && skip=2
      local nc; nc=$(tail -n +"$skip" "$work/ref/$name/$f" 2>/dev/null | head -n 1 | awk -F, '{print NF}')
      [ -n "$nc" ] || nc=1
      cmp -s <(tail -n +"$skip" "$work/new/$name/$f" 2>/dev/null | cut -d, -f"1-$nc") <(tail -n +"$skip" "$work/ref/$name/$f" 2>/dev/null) || { echo "DIFF $name: $f"; bad=1; }
    elif [[ $f == *.h5 ]]; then  # HDF5: the same values and attributes (scripts/h5_same.py), not bytes
      /usr/bin/python3 "$src/scripts/h5_same.py" "$work/new/$name/$f" "$work/ref/$name/$f" >/dev/null 2>&1 || { echo "DIFF $name: $f"; bad=1; }
    elif ! cmp -s "$work/new/$name/$f" "$work/ref/$name/$f"; then echo "DIFF $name: $f"; bad=1; fi
  done
  [ $bad = 0 ] && echo "same $name ($(echo "$files" | wc -w) files)" || fail=1
}

R="run --experiments 2 --trials 3 --quiet --threads 2"
run ref_ode_cvode           $R --record-trajectory
run ref_kin_pub_act         $R --body kinematic --integrator euler --record-trajectory --record-activity
run ref_ode_pub             $R --integrator euler --record-trajectory
run paper_kin_euler         $R --preset paper --body kinematic --integrator euler --record-trajectory --record-activity
run paper_ode_cvode_act     $R --preset paper --record-activity
run ref_kin_plain           $R --body kinematic --integrator euler --set numerics.euler_scheme=plain --record-trajectory
run ref_kin_cvode_forward   $R --body kinematic --set replay.mechanism=forward --record-trajectory
run ref_kin_pub_forward     $R --body kinematic --integrator euler --set replay.mechanism=forward --record-trajectory
run ref_kin_pub_shuffled    $R --body kinematic --integrator euler --set replay.mechanism=shuffled --record-trajectory
run ref_kin_cvode_shuffled  $R --body kinematic --set replay.mechanism=shuffled --record-activity
run ref_kin_pub_none        $R --body kinematic --integrator euler --set replay.mechanism=none
run ref_kin_cvode_off       $R --body kinematic --replay off --record-trajectory
run ref_kin_pub_reversal    $R --body kinematic --integrator euler --set task.kind=reversal --set goal.move_after_trial=1 --record-trajectory
run ref_kin_cvode_reversal  $R --body kinematic --set task.kind=reversal --set goal.move_after_trial=2 --record-trajectory
run ref_kin_cvode_wallrun   $R --body kinematic --set wall.network=running --record-trajectory --record-activity
run paper_kin_euler_wallrun $R --preset paper --body kinematic --integrator euler --set wall.network=running --record-trajectory
run ref_kin_pub_sample_all  $R --body kinematic --integrator euler --set learn.exploration_y=sample --set trial.reset=all --record-trajectory
run ref_kin_cvode_sample_all $R --body kinematic --set learn.exploration_y=sample --set trial.reset=all --record-activity
run paper_ode_euler         $R --preset paper --integrator euler --record-trajectory
run ref_kin_pub_act_h5      $R --body kinematic --integrator euler --record-activity --format hdf5

T="trace --snapshot-at 1,5"
run tr_ref_pub       $T --trajectory "$traj/winding_two_goals.csv" --integrator euler
run tr_ref_cvode     $T --trajectory "$traj/winding_two_goals.csv"
run tr_paper_euler   $T --trajectory "$traj/winding_two_goals.csv" --preset paper --integrator euler
run tr_paper_cvode   $T --trajectory "$traj/straight_goal.csv" --preset paper
run tr_shuffled      $T --trajectory "$traj/winding_two_goals.csv" --set replay.mechanism=shuffled
run tr_forward_pub   $T --trajectory "$traj/winding_two_goals.csv" --integrator euler --set replay.mechanism=forward
run tr_sample_pub    $T --trajectory "$traj/winding_two_goals.csv" --integrator euler --set learn.exploration_y=sample
run tr_sample_cvode  $T --trajectory "$traj/winding_two_goals.csv" --set learn.exploration_y=sample --set wall.network=running
# A recorded closed-loop trajectory (goals, walls, new starts) as a trace: the reward column's -1
# rows (the wall procedure) and pose jumps. Made by the reference binary, first 3,000 rows.
rec=$work/recorded.csv
{ echo "t,x,y,theta,reward"; tail -n +2 "$work/ref/ref_kin_pub_act/trajectories/exp_00000.csv" | head -n 3000 | cut -d, -f2-; } >"$rec"
run tr_recorded_pub   $T --trajectory "$rec" --integrator euler
run tr_recorded_cvode $T --trajectory "$rec"
run tr_recorded_plain $T --trajectory "$rec" --preset paper --integrator euler --set wall.network=running
run tr_recorded_h5    $T --trajectory "$rec" --format hdf5
run tr_golden_pub    $T --trajectory "$src/tests/golden/data/trajectory.csv" --weights "$src/tests/golden/data/weights.csv" --integrator euler

echo "$n configurations; $([ $fail = 0 ] && echo 'all byte-identical' || echo 'DIFFERENCES')"
exit $fail
