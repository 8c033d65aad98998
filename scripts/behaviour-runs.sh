#!/bin/bash
# behaviour-runs.sh BIN OUT [SRC]: the deterministic runs that show a restructuring changed no
# behaviour (issue 16): simulate on seeds 1-20, the fleet scenarios and the paper scenarios, each
# result in OUT. Run it with the binary before and after, then scripts/behaviour-table.py.
set -u
BIN=$1; OUT=$2; SRC=${3:-/work/main}
mkdir -p "$OUT"
for s in $(seq 1 20); do
  "$BIN" simulate --robots 6 --jobs 30 --seed $s --duration 7200 --json --jobs-detail --quiet \
    --events "$OUT/events_$s.txt" > "$OUT/sim_$s.json" 2> "$OUT/sim_$s.err"
done
for f in fleet_head_on_corridor fleet_intersection_four fleet_overtake_person paper_a_straight_corridor paper_b_turning_corridor paper_c_comparison; do
  "$BIN" scenario run "$SRC/scenarios/$f.yaml" --json --out "$OUT/scen_$f" > "$OUT/scen_$f.json" 2> "$OUT/scen_$f.err"
done
"$BIN" paper --scenarios "$SRC/scenarios" --out "$OUT/paper" > "$OUT/paper.txt" 2>&1
echo done > "$OUT/DONE"
