# A bed overtakes a slow person walking the same way along the main corridor of the built-in ward
# (issue 4). The person is given to the coordinator as the tracker would give it (CVTR); the bed's
# MPC goes round on the free side. Format: docs/scenario-format.md, "Fleet scenarios".
name: fleet_overtake_person
description: >
  Bed overtaking_bed drives east along the main corridor from x = 36 to x = 57 at up to 5 km/h. A
  person (0.5 m x 0.5 m) walks east at 0.4 m/s 0.65 m right of the corridor's centre, starting at
  x = 40, east of the nurse station's slow zone (in the slow zone a bed follows a slow person
  rather than overtake: docs/fleet.md).
facility: builtin
robots:
  - id: overtaking_bed
    kind: bed
    start: {x: 36.0, y: 17.45, heading_deg: 0.0}
    goal: {x: 57.0, y: 17.45, heading_deg: 0.0}
obstacles:
  - name: slow_person
    box: {length: 0.5, width: 0.5}
    pose: {x: 40.0, y: 16.8, heading_deg: 0.0}
    velocity: [0.4, 0.0]
end: {max_time: 120.0}
