#!/usr/bin/env python3
"""crossing-orders.py BIN OUTDIR: four robots at a four-way crossing of two 3 m corridors in all 24
orders of arrival (issue 17; docs/fleet.md, "What is left"). Draws the floor with
`BIN map generate --seed 1 --layout crossing --min-width 3 --max-width 3`, puts two beds (west,
east) and two carts (north, south) 8 m out on the four arms of the crossing at x 30.1, y 13.6,
each going straight across to 9 m beyond, leaving 2 s apart in the order named, and runs each
order as a fleet scenario (`BIN scenario run --json`), and each robot alone for its free-run
time. Prints per order who arrived and each one's time over its free run; exit status 1 unless
every robot arrives within 1.5 times its free run in every order."""
import itertools, json, os, subprocess, sys

binary, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
floor = os.path.join(out, "crossing_3m.yaml")
subprocess.run([binary, "map", "generate", "--seed", "1", "--layout", "crossing", "--min-width",
                "3", "--max-width", "3", "--out", floor], check=True, capture_output=True)
cx, cy, start, goal = 30.1, 13.6, 8.0, 9.0
arms = {"w": ("bed", (cx - start, cy, 0), (cx + goal, cy, 0)),
        "n": ("cart", (cx, cy + start, -90), (cx, cy - goal, -90)),
        "e": ("bed", (cx + start, cy, 180), (cx - goal, cy, 180)),
        "s": ("cart", (cx, cy - start, 90), (cx, cy + goal, 90))}

def pose(p):
    return f"{{x: {p[0]}, y: {p[1]}, heading_deg: {p[2]}}}"

def run(name, robots):
    path = os.path.join(out, name + ".yaml")
    with open(path, "w") as f:
        f.write(f"name: {name}\nfacility: crossing_3m.yaml\nrobots:\n")
        for arm, depart in robots:
            kind, a, b = arms[arm]
            f.write(f"  - id: {arm}\n    kind: {kind}\n    start: {pose(a)}\n    goal: {pose(b)}\n"
                    f"    depart: {depart}\n")
        f.write("end: {max_time: 240.0}\n")
    r = subprocess.run([binary, "scenario", "run", path, "--json", "--out", out],
                       capture_output=True, text=True)
    return {x["id"]: x for x in json.loads(r.stdout)["robots"]}

alone = {arm: run("alone_" + arm, [(arm, 0.0)])[arm]["time_to_goal"] for arm in arms}
print("alone: " + ", ".join(f"{a} {t:.1f} s" for a, t in alone.items()))
good = 0
for order in itertools.permutations("wnes"):
    robots = run("order_" + "".join(order), [(a, 2.0 * k) for k, a in enumerate(order)])
    ratios = {a: (r["time_to_goal"] / alone[a] if r["reached"] else None) for a, r in robots.items()}
    ok = all(v is not None and v <= 1.5 for v in ratios.values())
    good += ok
    print("".join(order), "ok  " if ok else "SLOW" if all(ratios.values()) else "GRIDLOCK",
          " ".join(f"{a}:{'x%.2f' % v if v else 'never'}" for a, v in ratios.items()))
print(f"{good} of 24 orders with every robot within 1.5 times its free run")
sys.exit(0 if good == 24 else 1)
