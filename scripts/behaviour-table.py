#!/usr/bin/env python3
"""behaviour-table.py BEFORE AFTER: compares two directories written by behaviour-runs.sh and prints
a Markdown table: per simulate seed the jobs completed, deadlocks, collisions, lost and the mean
completion time, before and after; then the fleet and paper scenarios; then every difference of a
job's outcome or finishing time. Exit status 1 when any outcome differs."""
import json, os, sys

before, after = sys.argv[1], sys.argv[2]
differs = False

def load(d, name):
    p = os.path.join(d, name)
    if not os.path.exists(p) or os.path.getsize(p) == 0:
        return None
    with open(p) as f:
        return json.load(f)

print("| seed | completed | deadlocks | collisions | lost | mean completion s | p95 s | jobs whose finish differs |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
notes = []
for s in range(1, 21):
    a, b = load(before, f"sim_{s}.json"), load(after, f"sim_{s}.json")
    if a is None or b is None:
        print(f"| {s} | missing | | | | | | |")
        differs = True
        continue
    def pair(k):
        return f"{a[k]}" if a[k] == b[k] else f"{a[k]} -> {b[k]}"
    ja = {j["id"]: j for j in a.get("jobs", [])}
    jb = {j["id"]: j for j in b.get("jobs", [])}
    changed = [i for i in ja if ja[i] != jb.get(i)]
    for i in changed:
        notes.append(f"seed {s} {i}: {ja[i].get('state')} {ja[i].get('finished_s')} by {ja[i].get('robot')} -> "
                     f"{jb.get(i, {}).get('state')} {jb.get(i, {}).get('finished_s')} by {jb.get(i, {}).get('robot')}")
    for k in ("jobs_completed", "deadlocks", "collisions", "jobs_lost", "completion_time_s", "long_waits",
              "distance_m", "min_clearance_robots"):
        if a[k] != b[k]:
            differs = True
    ct = lambda d, k: d["completion_time_s"][k]
    mean = f"{ct(a,'mean')}" if ct(a,'mean') == ct(b,'mean') else f"{ct(a,'mean')} -> {ct(b,'mean')}"
    p95 = f"{ct(a,'p95')}" if ct(a,'p95') == ct(b,'p95') else f"{ct(a,'p95')} -> {ct(b,'p95')}"
    print(f"| {s} | {pair('jobs_completed')} | {pair('deadlocks')} | {pair('collisions')} | {pair('jobs_lost')} | "
          f"{mean} | {p95} | {len(changed)} |")

print()
print("| scenario | goals | collisions | min clearance robots (paper: obstacles) m | walls m | time s | robots' time to goal s |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for f in sorted(os.listdir(before)):
    if not (f.startswith("scen_") and f.endswith(".json")):
        continue
    a, b = load(before, f), load(after, f)
    if a is None or b is None:
        print(f"| {f[5:-5]} | missing | | | | | |")
        differs = True
        continue
    for d in (a, b):  # a one-robot scenario (the paper's): its summary's own names
        if "robots" not in d:
            d.setdefault("goals_reached", 1 if d.get("reached_end") else 0)
            d.setdefault("collisions", 1 if d.get("collision") else 0)
            d.setdefault("time", d.get("time_to_end"))
            d.setdefault("min_clearance_robots", d.get("min_clearance_obstacles"))
    def pair(k):
        return f"{a.get(k)}" if a.get(k) == b.get(k) else f"{a.get(k)} -> {b.get(k)}"
    def ttg(d):
        if "robots" in d:
            return [r["time_to_goal"] for r in d["robots"]]
        return d.get("time_to_goal", d.get("time"))
    t = f"{ttg(a)}" if ttg(a) == ttg(b) else f"{ttg(a)} -> {ttg(b)}"
    goals = f"{a.get('goals_reached', a.get('reached'))}/{a.get('goals_total', 1)}"
    goals_b = f"{b.get('goals_reached', b.get('reached'))}/{b.get('goals_total', 1)}"
    g = goals if goals == goals_b else f"{goals} -> {goals_b}"
    for k in ("collisions", "min_clearance_robots", "min_clearance_walls", "time"):
        if a.get(k) != b.get(k):
            differs = True
    if ttg(a) != ttg(b) or goals != goals_b:
        differs = True
    print(f"| {f[5:-5]} | {g} | {pair('collisions')} | {pair('min_clearance_robots')} | {pair('min_clearance_walls')} | {pair('time')} | {t} |")

def strip(x):
    # Timings are the machine's, not the run's behaviour.
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if "time_us" not in k and "solve_time" not in k and "wall" not in k}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x

pa, pb = os.path.join(before, "paper"), os.path.join(after, "paper")
if os.path.isdir(pa) and os.path.isdir(pb):
    names = sorted(f for f in os.listdir(pa) if f.endswith("_summary.json"))
    diff = [f for f in names if not os.path.exists(os.path.join(pb, f))
            or strip(json.load(open(os.path.join(pa, f)))) != strip(json.load(open(os.path.join(pb, f))))]
    print()
    print(f"paper scenarios, {len(names)} runs (scenario x variant summaries without timings): "
          f"{'identical' if not diff else 'differ: ' + ', '.join(diff)}")
    differs = differs or bool(diff)

if notes:
    print()
    print("Jobs whose outcome or finishing time differs:")
    for n in notes:
        print("- " + n)
sys.exit(1 if differs else 0)
