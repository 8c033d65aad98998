# Scenario C of /work/shared/design/paper-scenarios.md (the paper's Fig. 8): run it once with the
# proposed variant and once with "plain" (no prediction, no wheel-speed-difference constraint),
# choosing the variant on the command line.
# Format: docs/scenario-format.md. Units: SI; keys ending in _deg are degrees.
name: paper_c_comparison
description: >
  Straight 5 m wide corridor, start at the lower left (0, -1.5). A static box at 90 deg stands
  above the start line; at t = 5 s a small square appears at the upper wall at x = 16 and crosses
  the corridor southwards at 0.4 m/s. Ends when the C.G. passes x = 30 or at t = 40 s.

robot: {l_f: 1.2, l_r: 1.2, length: 2.6, width: 1.0}

walls:
  - [[-5.0, -2.5], [35.0, -2.5]]
  - [[-5.0, 2.5], [35.0, 2.5]]

reference:
  polyline: [[0.0, 0.0], [30.0, 0.0]]
  fillet_radius: 0.0
  speed: 1.3888889          # 5 km/h, both wheels
  heading: {fixed_deg: 0.0}

start: {x: 0.0, y: -1.5, heading_deg: 0.0, v_f: 1.3888889, v_r: 1.3888889,
        delta_f_deg: 0.0, delta_r_deg: 0.0}

obstacles:
  - name: static_box
    box: {length: 2.0, width: 0.8}
    pose: {x: 6.0, y: 0.6, heading_deg: 90.0}
  - name: crosser
    box: {length: 0.6, width: 0.6}
    pose: {x: 16.0, y: 2.2, heading_deg: 0.0}    # at t = 5 s (its appear time)
    velocity: [0.0, -0.4]                        # m/s, world frame: south
    turn_rate_deg: 0.0
    appear: 5.0
    # Gone once wholly below the lower wall: centre at y = -2.8, i.e. 5.0 m of travel at 0.4 m/s
    # after it appeared, 5 + 12.5 = 17.5 s.
    disappear: 17.5

end: {max_time: 40.0, reach_reference_end: true}

plant: {substeps: 100}      # 1 ms RK4 sub-steps at T_s = 0.1 s

controller:
  variant: proposed         # the comparison run picks "plain" on the command line
