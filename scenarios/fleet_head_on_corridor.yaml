# Two beds meet head-on in the built-in ward's 3 m main corridor (issue 4). Each is given its own
# route along the corridor's centre; the fleet coordinator runs one APF-MPC per bed, each seeing
# the other along its latest predicted plan, and the keep-right rule moves each bed's reference
# to its right while the other approaches. Format: docs/scenario-format.md, "Fleet scenarios".
name: fleet_head_on_corridor
description: >
  Bed east_bed drives east along the main corridor (y 15.95 to 18.95) from x = 14 to x = 44,
  bed west_bed drives west from x = 44 to x = 14, both at up to 5 km/h; they meet half way.
facility: builtin
robots:
  - id: east_bed
    kind: bed
    start: {x: 12.0, y: 17.45, heading_deg: 0.0}
    goal: {x: 44.0, y: 17.45, heading_deg: 0.0}
  - id: west_bed
    kind: bed
    start: {x: 46.0, y: 17.45, heading_deg: 180.0}
    goal: {x: 14.0, y: 17.45, heading_deg: 180.0}
end: {max_time: 120.0}
