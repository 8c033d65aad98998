# Four robots meet where the middle cross corridor (x 31.8 to 34.2) joins the main corridor of the
# built-in ward (issue 4), from all three arms of the junction: a bed and a cart head-on along the
# main corridor, a cart coming up the cross corridor and turning east behind the bed, and a cart
# turning off the main corridor down the cross corridor past the one coming up. Who goes first is
# the right-of-way rule's (docs/fleet.md). Format: docs/scenario-format.md, "Fleet scenarios".
name: fleet_intersection_four
description: >
  Bed east_bed and cart west_cart pass each other along the main corridor at the junction; cart
  north_cart comes up the cross corridor and turns east; cart south_cart turns off the main
  corridor into the cross corridor.
facility: builtin
robots:
  - id: east_bed
    kind: bed
    start: {x: 20.0, y: 17.45, heading_deg: 0.0}
    goal: {x: 46.0, y: 17.45, heading_deg: 0.0}
  - id: west_cart
    kind: cart
    start: {x: 48.0, y: 17.45, heading_deg: 180.0}
    goal: {x: 20.0, y: 17.45, heading_deg: 180.0}
  - id: north_cart
    kind: cart
    start: {x: 33.0, y: 10.5, heading_deg: 90.0}
    goal: {x: 54.0, y: 17.45, heading_deg: 0.0}
  - id: south_cart
    kind: cart
    start: {x: 26.0, y: 17.45, heading_deg: 0.0}
    goal: {x: 33.0, y: 10.0, heading_deg: -90.0}
end: {max_time: 150.0}
