# Scenario A of /work/shared/design/paper-scenarios.md (the paper's Fig. 6).
# Format: docs/scenario-format.md. Units: SI; keys ending in _deg are degrees.
name: paper_a_straight_corridor
description: >
  Straight 5 m wide corridor (walls y = -2.5 and y = +2.5). Two static boxes at 60 deg block the
  centre line; the robot must pass below O1 and above O2. Ends when the C.G. passes x = 40 or at
  t = 40 s.

robot: {l_f: 1.2, l_r: 1.2, length: 2.6, width: 1.0}

walls:
  - [[-5.0, -2.5], [45.0, -2.5]]
  - [[-5.0, 2.5], [45.0, 2.5]]

reference:
  polyline: [[0.0, 0.0], [40.0, 0.0]]
  fillet_radius: 0.0
  speed: 1.3888889          # 5 km/h, both wheels
  heading: {fixed_deg: 0.0}

start: {x: 0.0, y: 0.0, heading_deg: 0.0, v_f: 1.3888889, v_r: 1.3888889,
        delta_f_deg: 0.0, delta_r_deg: 0.0}

obstacles:
  - name: O1
    box: {length: 2.0, width: 0.8}
    pose: {x: 12.0, y: 0.9, heading_deg: 60.0}
  - name: O2
    box: {length: 2.0, width: 0.8}
    pose: {x: 24.0, y: -0.9, heading_deg: 60.0}

end: {max_time: 40.0, reach_reference_end: true}

plant: {substeps: 100}      # 1 ms RK4 sub-steps at T_s = 0.1 s

controller:
  variant: proposed         # Table I for everything else; the command line may override
