#!/usr/bin/env python3
"""crossing-orders.py BIN OUTDIR [--coordinator]: four robots at a four-way crossing of two 3 m
corridors in all 24 orders of arrival (issue 17; docs/floor-plans.md, "Four robots at a
crossing"). Draws the floor with `BIN map generate --seed 1 --layout crossing --min-width 3
--max-width 3`, puts two beds (west, east) and two carts (north, south) 8 m out on the four arms of
the crossing at x 30.1, y 13.6, each going straight across to a place 9 m beyond (goal_w, ...,
added to the floor), leaving 2 s apart in the order named, and runs each order as a fleet scenario
(`BIN scenario run --json`), and each robot alone for its free-run time. The robots are the
lifecycle's, as in `serve` (their goals are places), and the crossing's square is marked a
junction; with --coordinator their goals are poses and the coordinator alone drives them (keep
right and the pairwise right of way, no traffic rules).
Prints per order who arrived and each one's time over its free run; exit status 1 unless every
robot arrives within 1.5 times its free run in every order. tests/runs/crossing_orders_test.cpp
checks that every robot arrives."""
import itertools, json, os, subprocess, sys

binary, out = sys.argv[1], sys.argv[2]
coordinator_only = "--coordinator" in sys.argv[3:]
os.makedirs(out, exist_ok=True)
floor = os.path.join(out, "crossing_3m.yaml")
subprocess.run([binary, "map", "generate", "--seed", "1", "--layout", "crossing", "--min-width",
                "3", "--max-width", "3", "--out", floor], check=True, capture_output=True)
cx, cy, start, goal = 30.1, 13.6, 8.0, 9.0
arms = {"w": ("bed", (cx - start, cy, 0), (cx + goal, cy, 0)),
        "n": ("cart", (cx, cy + start, -90), (cx, cy - goal, -90)),
        "e": ("bed", (cx + start, cy, 180), (cx - goal, cy, 180)),
        "s": ("cart", (cx, cy - start, 90), (cx, cy + goal, 90))}
with open(floor) as f:
    text = f.read()
goal_places = "".join(f"  - {{name: goal_{a}, kind: parking, pose: {{x: {b[0]}, y: {b[1]}, "
                      f"heading_deg: {b[2]}}}}}\n" for a, (_, _, b) in arms.items())
# The crossing's square, marked a junction (SectionSettings::derive_junctions would give the same
# square, but is off by default: docs/floor-plans.md, "Four robots at a crossing").
junction = (f"  - {{name: crossing_junction, junction: true, polygon: [[{cx - 1.5}, {cy - 1.5}], "
            f"[{cx + 1.5}, {cy - 1.5}], [{cx + 1.5}, {cy + 1.5}], [{cx - 1.5}, {cy + 1.5}]]}}\n")
text = text.replace("places:\n", "places:\n" + goal_places, 1)
with open(floor, "w") as f:
    f.write(text.replace("zones:\n", "zones:\n" + junction, 1))

def pose(p):
    return f"{{x: {p[0]}, y: {p[1]}, heading_deg: {p[2]}}}"

def run(name, robots):
    path = os.path.join(out, name + ".yaml")
    with open(path, "w") as f:
        f.write(f"name: {name}\nfacility: crossing_3m.yaml\nrobots:\n")
        for arm, depart in robots:
            kind, a, b = arms[arm]
            f.write(f"  - id: {arm}\n    kind: {kind}\n    start: {pose(a)}\n"
                    f"    goal: {pose(b) if coordinator_only else 'goal_' + arm}\n"
                    f"    depart: {depart}\n")
        f.write("end: {max_time: 240.0}\n")
    r = subprocess.run([binary, "scenario", "run", path, "--json", "--out", out],
                       capture_output=True, text=True)
    return {x["id"]: x for x in json.loads(r.stdout)["robots"]}

alone = {arm: run("alone_" + arm, [(arm, 0.0)])[arm]["time_to_goal"] for arm in arms}
print("alone: " + ", ".join(f"{a} {t:.1f} s" for a, t in alone.items()))
good = stuck = 0
arrived = []
for order in itertools.permutations("wnes"):
    robots = run("order_" + "".join(order), [(a, 2.0 * k) for k, a in enumerate(order)])
    ratios = {a: (r["time_to_goal"] / alone[a] if r["reached"] else None) for a, r in robots.items()}
    ok = all(v is not None and v <= 1.5 for v in ratios.values())
    good += ok
    stuck += not all(ratios.values())
    arrived += [v for v in ratios.values() if v]
    print("".join(order), "ok  " if ok else "SLOW" if all(ratios.values()) else "GRIDLOCK",
          " ".join(f"{a}:{'x%.2f' % v if v else 'never'}" for a, v in ratios.items()))
print(f"{good} of 24 orders with every robot within 1.5 times its free run; {stuck} gridlocked; "
      f"of {len(arrived)} arrivals the mean x{sum(arrived) / max(1, len(arrived)):.2f}, "
      f"the worst x{max(arrived, default=0):.2f}")
sys.exit(0 if good == 24 else 1)
