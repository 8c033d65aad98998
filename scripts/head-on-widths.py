#!/usr/bin/env python3
"""head-on-widths.py BIN OUTDIR [W,W,...]: two beds meeting head-on in a corridor of each width, on
the MPCs alone (issue 17; docs/floor-plans.md, "Lanes by width"). For each width W (default 2.2 to
3.4 m) writes a facility of two 8 m x 8 m halls joined by a 20 m corridor zone W m wide (walls
0.3 m thick outside the free space), and runs `BIN scenario run --json` with one bed crossing from
the west hall to the east (its free run) and with two, one each way, leaving together. Prints per
width the free run and whether and when each of the two arrived (300 s at most)."""
import json, os, subprocess, sys

binary, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
widths = sys.argv[3] if len(sys.argv) > 3 else "2.2,2.4,2.5,2.6,2.7,2.8,3.0,3.2,3.4"
d = 0.15  # half the wall thickness
for W in [float(x) for x in widths.split(",")]:
    c0, c1 = 4 - W/2, 4 + W/2
    pts = [(-d,-d),(8+d,-d),(8+d,c0-d),(28-d,c0-d),(28-d,-d),(36+d,-d),(36+d,8+d),(28-d,8+d),(28-d,c1+d),(8+d,c1+d),(8+d,8+d),(-d,8+d),(-d,-d)]
    P = lambda l: "[" + ", ".join(f"[{x:.3f}, {y:.3f}]" for x,y in l) + "]"
    isns = [(4,4),(32,4)] + [(x,4) for x in range(10, 28, 4)]
    fac = f"""name: two_halls_{W}
description: two 8 m halls joined by a 20 m corridor {W} m wide
outline: {P([(-0.3,-0.3),(36.3,-0.3),(36.3,8.3),(-0.3,8.3)])}
walls:
  - {{name: outer, points: {P(pts)}, thickness: 0.3}}
zones:
  - {{name: corridor, polygon: {P([(8,c0),(28,c0),(28,c1),(8,c1)])}}}
places:
  - {{name: west, kind: parking, pose: {{x: 4, y: 4, heading_deg: 0}}}}
  - {{name: east, kind: parking, pose: {{x: 32, y: 4, heading_deg: 180}}}}
isns:
""" + "".join(f"  - {{id: isn_{i:02d}, position: [{x}, {y}, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 80, range: 6, detection_rate: 10, cloud_rate: 2}}\n" for i,(x,y) in enumerate(isns))
    fp = os.path.join(out, f"halls_{W}.yaml"); open(fp, "w").write(fac)
    def run(name, robots):
        sp = os.path.join(out, f"{name}.yaml")
        with open(sp, "w") as f:
            f.write(f"name: {name}\nfacility: halls_{W}.yaml\nrobots:\n")
            for rid, a, b in robots:
                f.write(f"  - id: {rid}\n    kind: bed\n    start: {{x: {a[0]}, y: 4, heading_deg: {a[1]}}}\n    goal: {{x: {b[0]}, y: 4, heading_deg: {b[1]}}}\n")
            f.write("end: {max_time: 300.0}\n")
        r = subprocess.run([binary, "scenario", "run", sp, "--json", "--out", out], capture_output=True, text=True)
        try: return {x["id"]: x for x in json.loads(r.stdout)["robots"]}
        except Exception: print(r.stderr[-500:]); return {}
    w = ("w", (3, 0), (33, 0)); e = ("e", (33, 180), (3, 180))
    alone = run(f"alone_{W}", [w])["w"]["time_to_goal"]
    both = run(f"both_{W}", [w, e])
    line = f"W {W}: alone {alone:.1f} s; " + ", ".join(f"{k} {'arrived' if v['reached'] else 'NOT'} {v['time_to_goal'] if v['time_to_goal'] is not None else '-'} s" for k, v in both.items())
    print(line, flush=True)
