# Scenario B of /work/shared/design/paper-scenarios.md (the paper's Fig. 7).
# Format: docs/scenario-format.md. Units: SI; keys ending in _deg are degrees.
name: paper_b_turning_corridor
description: >
  Sharp 90 deg left turn in a tight 4 m wide orthogonal corridor (east, then north). A static box
  blocks the east leg (pass above it, about t = 7 s); a small square walks north along the inner
  wall of the north leg at 0.4 m/s for the whole run and is overtaken. Ends when the C.G. passes
  y = 25 in the north leg or at t = 60 s.

robot: {l_f: 1.2, l_r: 1.2, length: 2.6, width: 1.0}

walls:
  - [[-5.0, -2.0], [32.0, -2.0], [32.0, 30.0]]   # outer
  - [[-5.0, 2.0], [28.0, 2.0], [28.0, 30.0]]     # inner

reference:
  polyline: [[0.0, 0.0], [30.0, 0.0], [30.0, 25.0]]
  fillet_radius: 2.0
  speed: 1.3888889          # 5 km/h, both wheels
  heading: tangent          # the direction of travel: 0, then 90 deg

start: {x: 0.0, y: 0.0, heading_deg: 0.0, v_f: 1.3888889, v_r: 1.3888889,
        delta_f_deg: 0.0, delta_r_deg: 0.0}

obstacles:
  - name: static_box
    box: {length: 2.0, width: 0.8}
    pose: {x: 11.0, y: -0.9, heading_deg: 90.0}
  - name: walker
    box: {length: 0.6, width: 0.6}
    pose: {x: 29.0, y: 2.0, heading_deg: 90.0}   # at t = 0 (its appear time)
    velocity: [0.0, 0.4]                         # m/s, world frame: north
    turn_rate_deg: 0.0
    appear: 0.0                                  # present for the whole run (no disappear)

end: {max_time: 60.0, reach_reference_end: true}

plant: {substeps: 100}      # 1 ms RK4 sub-steps at T_s = 0.1 s

controller:
  variant: proposed         # Table I for everything else; the command line may override
