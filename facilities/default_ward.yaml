# The built-in default ward of wardfleet (DefaultFacility(), compiled into the library).
#
# One floor of a hospital ward, about 60 m x 25 m, plus a link corridor to radiology leaving it to
# the west. Format: docs/facility-format.md. Metres, degrees; x east, y north; the floor at z = 0.
#
#   - main corridor, 3.0 m clear, y 15.95..18.95, from the lift lobby (x = 9.075) to the east wall;
#     side corridor, 2.4 m clear, y 6.05..8.45, parallel to it; two cross corridors, 2.4 m clear
#     (x 31.8..34.2 and x 57.3..59.7), close the loop round the central core.
#   - 20 single patient rooms, 4.92 m x 5.6 m inside, each with a double-leaf bed door (1.6 m on the
#     3 m main corridor; 1.8 m on the 2.4 m side corridor, where a 2.6 m bed cannot turn head first
#     through 1.6 m with 0.15 m to spare: measured with the planner, docs/planner.md) and one
#     bed bay (the bed in the middle of the room, head to the outer wall): room_01..room_10 north
#     of the main corridor, room_11..room_20 south of the side corridor, both rows west to east.
#   - the core between the corridors: clean supply (pickups), parking alcoves, the nurse station
#     with its counter (a slow zone round it), soiled utility (dropoffs), charging alcoves and stores.
#   - the lift lobby at the west end with two bed lifts; the link corridor to radiology leaves it
#     through the west wall (the place 'radiology' at its end, before the closed radiology door).
#   - ceiling ISNs 2.9 m up along every corridor, the lobby and the link, fields of view overlapping.
#
# Robots: beds 2.6 m x 1.0 m, carts 1.2 m x 0.7 m. Every door on a bed's way is at least 1.6 m wide;
# every bay, alcove and lobby place holds a bed with at least 0.15 m to spare.

name: default_ward
description: >-
  Default ward: 20 single rooms on a 3 m main corridor and a 2.4 m side corridor,
  clean supply, soiled utility, nurse station, parking and charging alcoves, lift lobby and
  the link corridor to radiology.
band_min: 0.05
band_max: 2.0

# The floor: the outer faces of the outer walls, and the link corridor's stub to the west.
outline: [[0, 0], [60, 0], [60, 25], [0, 25], [0, 13.85], [-8, 13.85], [-8, 11.15], [0, 11.15]]

# Walls: polylines along their centre lines. Outer walls 0.3 m thick, inner walls 0.15 m.
walls:
  # outer wall, closed
  - name: exterior
    points: [[0.15, 0.15], [59.85, 0.15], [59.85, 24.85], [0.15, 24.85], [0.15, 0.15]]
    thickness: 0.3
  # the link corridor, 2.4 m clear
  - name: radiology_link
    points: [[2.975, 11.225], [-7.925, 11.225], [-7.925, 13.775], [2.975, 13.775]]
  # north rooms and north stair | main corridor and lobby
  - {name: corridor_north, points: [[0.15, 19.025], [59.85, 19.025]]}
  # south rooms and south stair | side corridor and lobby
  - {name: corridor_south, points: [[0.15, 5.975], [59.85, 5.975]]}
  # lobby | ward
  - {name: lobby_east, points: [[9.075, 0.15], [9.075, 24.85]]}
  # north lift shaft
  - {name: lift_a_shaft, points: [[2.975, 13.775], [2.975, 19.025]]}
  # south lift shaft
  - {name: lift_b_shaft, points: [[2.975, 5.975], [2.975, 11.225]]}
  # main corridor south wall, west core: alcoves, nurse station
  - name: core_west_north
    points: [[9.075, 15.875], [16.35, 15.875], [16.35, 14.275], [20.1, 14.275], [20.1, 15.875],
             [20.4, 15.875], [20.4, 14.275], [24.15, 14.275], [24.15, 15.875], [24.4, 15.875],
             [24.4, 8.525]]
  # middle cross corridor west wall, side corridor north wall
  - {name: core_west_south, points: [[31.725, 15.875], [31.725, 8.525], [9.075, 8.525]]}
  - {name: nurse_station_back, points: [[24.4, 12], [31.725, 12]]}
  - {name: clean_supply_east, points: [[15.975, 8.525], [15.975, 15.875]]}
  # east core, closed: charging and parking alcoves
  - name: core_east
    points: [[34.275, 8.525], [34.275, 15.875], [41, 15.875], [41, 14.275], [44.75, 14.275],
             [44.75, 15.875], [45.05, 15.875], [45.05, 14.275], [48.8, 14.275], [48.8, 15.875],
             [49.1, 15.875], [49.1, 14.275], [52.85, 14.275], [52.85, 15.875], [53.15, 15.875],
             [53.15, 14.275], [56.9, 14.275], [56.9, 15.875], [57.225, 15.875], [57.225, 8.525],
             [34.275, 8.525]]
  - {name: soiled_utility_east, points: [[40.575, 8.525], [40.575, 15.875]]}
  - {name: linen_store_east, points: [[48.975, 8.525], [48.975, 15.875]]}
  # between room_01 and room_02
  - {name: rooms_north_01, points: [[14.145, 19.025], [14.145, 24.85]]}
  - {name: rooms_north_02, points: [[19.215, 19.025], [19.215, 24.85]]}
  - {name: rooms_north_03, points: [[24.285, 19.025], [24.285, 24.85]]}
  - {name: rooms_north_04, points: [[29.355, 19.025], [29.355, 24.85]]}
  - {name: rooms_north_05, points: [[34.425, 19.025], [34.425, 24.85]]}
  - {name: rooms_north_06, points: [[39.495, 19.025], [39.495, 24.85]]}
  - {name: rooms_north_07, points: [[44.565, 19.025], [44.565, 24.85]]}
  - {name: rooms_north_08, points: [[49.635, 19.025], [49.635, 24.85]]}
  - {name: rooms_north_09, points: [[54.705, 19.025], [54.705, 24.85]]}
  # between room_11 and room_12
  - {name: rooms_south_01, points: [[14.145, 0.15], [14.145, 5.975]]}
  - {name: rooms_south_02, points: [[19.215, 0.15], [19.215, 5.975]]}
  - {name: rooms_south_03, points: [[24.285, 0.15], [24.285, 5.975]]}
  - {name: rooms_south_04, points: [[29.355, 0.15], [29.355, 5.975]]}
  - {name: rooms_south_05, points: [[34.425, 0.15], [34.425, 5.975]]}
  - {name: rooms_south_06, points: [[39.495, 0.15], [39.495, 5.975]]}
  - {name: rooms_south_07, points: [[44.565, 0.15], [44.565, 5.975]]}
  - {name: rooms_south_08, points: [[49.635, 0.15], [49.635, 5.975]]}
  - {name: rooms_south_09, points: [[54.705, 0.15], [54.705, 5.975]]}

# Doors: openings in the wall through `position`, `width` along it. Closed doors are walls.
doors:
  # lobby | main corridor, 2.4 m smoke doors
  - {name: lobby_main_door, position: [9.075, 17.45], width: 2.4}
  # lobby | side corridor
  - {name: lobby_side_door, position: [9.075, 7.25], width: 2}
  # the link leaves through the west wall
  - {name: radiology_link_door, position: [0.15, 12.5], width: 2.4}
  # radiology's own door: closed, staff take over
  - {name: radiology_door, position: [-7.925, 12.5], width: 2, open: false}
  # bed lifts: closed, a wall for the robots
  - {name: lift_a_door, position: [2.975, 16.4], open: false}
  - {name: lift_b_door, position: [2.975, 8.6], open: false}
  # stairs: people only
  - {name: stair_north_door, position: [6, 19.025], width: 1.2}
  - {name: stair_south_door, position: [6, 5.975], width: 1.2}
  # core
  - {name: clean_supply_door, position: [12.525, 15.875]}
  - {name: equipment_store_door, position: [20.2, 8.525]}
  - {name: office_door, position: [28, 8.525], width: 1}
  - {name: soiled_utility_door, position: [37.45, 8.525], width: 1.8}  # on the side corridor: 1.8 m, as the rooms there
  - {name: linen_store_door, position: [44.8, 8.525]}
  - {name: staff_room_door, position: [53, 8.525], width: 1}
  # patient rooms: double-leaf bed doors, 1.6 m on the main corridor, 1.8 m on the side corridor
  - {name: room_01_door, position: [11.61, 19.025]}
  - {name: room_02_door, position: [16.68, 19.025]}
  - {name: room_03_door, position: [21.75, 19.025]}
  - {name: room_04_door, position: [26.82, 19.025]}
  - {name: room_05_door, position: [31.89, 19.025]}
  - {name: room_06_door, position: [36.96, 19.025]}
  - {name: room_07_door, position: [42.03, 19.025]}
  - {name: room_08_door, position: [47.1, 19.025]}
  - {name: room_09_door, position: [52.17, 19.025]}
  - {name: room_10_door, position: [57.24, 19.025]}
  - {name: room_11_door, position: [11.61, 5.975], width: 1.8}
  - {name: room_12_door, position: [16.68, 5.975], width: 1.8}
  - {name: room_13_door, position: [21.75, 5.975], width: 1.8}
  - {name: room_14_door, position: [26.82, 5.975], width: 1.8}
  - {name: room_15_door, position: [31.89, 5.975], width: 1.8}
  - {name: room_16_door, position: [36.96, 5.975], width: 1.8}
  - {name: room_17_door, position: [42.03, 5.975], width: 1.8}
  - {name: room_18_door, position: [47.1, 5.975], width: 1.8}
  - {name: room_19_door, position: [52.17, 5.975], width: 1.8}
  - {name: room_20_door, position: [57.24, 5.975], width: 1.8}

# Rooms: floor areas inside their walls' faces.
rooms:
  - {name: room_01, polygon: [[9.15, 19.1], [14.07, 19.1], [14.07, 24.7], [9.15, 24.7]]}
  - {name: room_02, polygon: [[14.22, 19.1], [19.14, 19.1], [19.14, 24.7], [14.22, 24.7]]}
  - {name: room_03, polygon: [[19.29, 19.1], [24.21, 19.1], [24.21, 24.7], [19.29, 24.7]]}
  - {name: room_04, polygon: [[24.36, 19.1], [29.28, 19.1], [29.28, 24.7], [24.36, 24.7]]}
  - {name: room_05, polygon: [[29.43, 19.1], [34.35, 19.1], [34.35, 24.7], [29.43, 24.7]]}
  - {name: room_06, polygon: [[34.5, 19.1], [39.42, 19.1], [39.42, 24.7], [34.5, 24.7]]}
  - {name: room_07, polygon: [[39.57, 19.1], [44.49, 19.1], [44.49, 24.7], [39.57, 24.7]]}
  - {name: room_08, polygon: [[44.64, 19.1], [49.56, 19.1], [49.56, 24.7], [44.64, 24.7]]}
  - {name: room_09, polygon: [[49.71, 19.1], [54.63, 19.1], [54.63, 24.7], [49.71, 24.7]]}
  - {name: room_10, polygon: [[54.78, 19.1], [59.7, 19.1], [59.7, 24.7], [54.78, 24.7]]}
  - {name: room_11, polygon: [[9.15, 0.3], [14.07, 0.3], [14.07, 5.9], [9.15, 5.9]]}
  - {name: room_12, polygon: [[14.22, 0.3], [19.14, 0.3], [19.14, 5.9], [14.22, 5.9]]}
  - {name: room_13, polygon: [[19.29, 0.3], [24.21, 0.3], [24.21, 5.9], [19.29, 5.9]]}
  - {name: room_14, polygon: [[24.36, 0.3], [29.28, 0.3], [29.28, 5.9], [24.36, 5.9]]}
  - {name: room_15, polygon: [[29.43, 0.3], [34.35, 0.3], [34.35, 5.9], [29.43, 5.9]]}
  - {name: room_16, polygon: [[34.5, 0.3], [39.42, 0.3], [39.42, 5.9], [34.5, 5.9]]}
  - {name: room_17, polygon: [[39.57, 0.3], [44.49, 0.3], [44.49, 5.9], [39.57, 5.9]]}
  - {name: room_18, polygon: [[44.64, 0.3], [49.56, 0.3], [49.56, 5.9], [44.64, 5.9]]}
  - {name: room_19, polygon: [[49.71, 0.3], [54.63, 0.3], [54.63, 5.9], [49.71, 5.9]]}
  - {name: room_20, polygon: [[54.78, 0.3], [59.7, 0.3], [59.7, 5.9], [54.78, 5.9]]}
  - {name: elevator_lobby, polygon: [[3.05, 6.05], [9, 6.05], [9, 18.95], [3.05, 18.95]]}
  - {name: stair_north, polygon: [[0.3, 19.1], [9, 19.1], [9, 24.7], [0.3, 24.7]]}
  - {name: stair_south, polygon: [[0.3, 0.3], [9, 0.3], [9, 5.9], [0.3, 5.9]]}
  - {name: clean_supply, polygon: [[9.15, 8.6], [15.9, 8.6], [15.9, 15.8], [9.15, 15.8]]}
  - {name: equipment_store, polygon: [[16.05, 8.6], [24.325, 8.6], [24.325, 14.2], [16.05, 14.2]]}
  - {name: nurse_station, polygon: [[24.475, 12.075], [31.65, 12.075], [31.65, 15.95], [24.475, 15.95]]}
  - {name: office, polygon: [[24.475, 8.6], [31.65, 8.6], [31.65, 11.925], [24.475, 11.925]]}
  - {name: soiled_utility, polygon: [[34.35, 8.6], [40.5, 8.6], [40.5, 15.8], [34.35, 15.8]]}
  - {name: linen_store, polygon: [[40.65, 8.6], [48.9, 8.6], [48.9, 14.2], [40.65, 14.2]]}
  - {name: staff_room, polygon: [[49.05, 8.6], [57.15, 8.6], [57.15, 14.2], [49.05, 14.2]]}

# Zones: named areas; speed_limit in m/s.
zones:
  # slow zones first: ZoneAt() returns the first zone containing a point
  - {name: slow_nurse_station, polygon: [[22.5, 12.075], [34.2, 12.075], [34.2, 18.95], [22.5, 18.95]], speed_limit: 0.6}
  - {name: slow_lobby_main_door, polygon: [[6.5, 15.95], [11.5, 15.95], [11.5, 18.95], [6.5, 18.95]], speed_limit: 0.5}
  - {name: slow_lobby_side_door, polygon: [[6.5, 6.05], [11.5, 6.05], [11.5, 8.45], [6.5, 8.45]], speed_limit: 0.5}
  - {name: slow_radiology_link_door, polygon: [[-1.5, 11.3], [5, 11.3], [5, 13.7], [-1.5, 13.7]], speed_limit: 0.5}
  # the corridors themselves, no limit of their own
  - {name: corridor_main, polygon: [[9.15, 15.95], [59.7, 15.95], [59.7, 18.95], [9.15, 18.95]]}
  - {name: corridor_side, polygon: [[9.15, 6.05], [59.7, 6.05], [59.7, 8.45], [9.15, 8.45]]}
  - {name: corridor_cross_middle, polygon: [[31.8, 8.45], [34.2, 8.45], [34.2, 15.95], [31.8, 15.95]]}
  - {name: corridor_cross_east, polygon: [[57.3, 8.45], [59.7, 8.45], [59.7, 15.95], [57.3, 15.95]]}
  - {name: corridor_radiology_link, polygon: [[-7.85, 11.3], [3.05, 11.3], [3.05, 13.7], [-7.85, 13.7]]}
  # the lift lobby: beds turn in it between its two doors, the lifts and the radiology link, so
  # the fleet lets one robot at a time drive through it
  - {name: junction_lift_lobby, polygon: [[3.05, 6.05], [9, 6.05], [9, 18.95], [3.05, 18.95]], junction: true}
  # the main corridor's west end: the lobby door, room_01's and clean supply's doors within 3.5 m,
  # where robots turning in and out of all three knotted (30 jobs, seed 4): one robot at a time
  - {name: junction_main_west, polygon: [[9.15, 15.95], [14.5, 15.95], [14.5, 18.95], [9.15, 18.95]], junction: true}
  # east of it, the main corridor before the parking alcoves and rooms 02 and 03: robots docking in
  # and out of parking_01 and parking_02 and turning into the two doors, with every cart's way to
  # clean supply and every bed's to the lobby, knotted there (30 jobs, seeds 5 and 8, session 10):
  # one robot at a time in each half, given up behind it as in a corridor cut into segments
  - {name: junction_main_parking_01, polygon: [[14.5, 15.95], [19.5, 15.95], [19.5, 18.95], [14.5, 18.95]], junction: true}
  - {name: junction_main_parking_02, polygon: [[19.5, 15.95], [24.5, 15.95], [24.5, 18.95], [19.5, 18.95]], junction: true}
  # the rest of the main corridor: 3 m is room for two robots driving straight, but not for a bed
  # turning into a door or out of an alcove while another passes, and robots meeting head-on there
  # stood for the rest of the run (30 jobs, 9 of 20 seeds, session 10). One lane: robots follow
  # each other through it, and one going the other way waits in a room, an alcove or at a mouth
  - {name: corridor_main_east, polygon: [[24.5, 15.95], [59.7, 15.95], [59.7, 18.95], [24.5, 18.95]], one_lane: true}

# Fixtures: solid at robot height (counters, shelving).
fixtures:
  # L-shaped counter, staff in and out at its east end
  - {name: nurse_station_counter, polygon: [[25.2, 12.9], [25.8, 12.9], [25.8, 14.6], [30.4, 14.6], [30.4, 15.2], [25.2, 15.2]]}
  - {name: clean_supply_shelves_west, polygon: [[9.15, 9.2], [9.75, 9.2], [9.75, 14.6], [9.15, 14.6]]}
  - {name: clean_supply_shelves_east, polygon: [[15.3, 9.2], [15.9, 9.2], [15.9, 14.6], [15.3, 14.6]]}
  - {name: clean_supply_shelves_south, polygon: [[10.3, 8.6], [14.75, 8.6], [14.75, 9.2], [10.3, 9.2]]}
  # sluice sinks and macerator along the north wall
  - {name: soiled_utility_sluice, polygon: [[35, 15.1], [39.9, 15.1], [39.9, 15.8], [35, 15.8]]}

# Places: where robots are sent. The pose is the robot's centre; heading_deg its heading there
# (a bed: head first). Beds in bays face the head wall; alcove places lie along the wall, and a
# robot moves straight (sideways) into and out of them from their approach on the main corridor's
# centre line.
places:
  - {name: bay_01, kind: bed_bay, pose: {x: 11.61, y: 22.7, heading_deg: 90}, room: room_01}
  - {name: bay_02, kind: bed_bay, pose: {x: 16.68, y: 22.7, heading_deg: 90}, room: room_02}
  - {name: bay_03, kind: bed_bay, pose: {x: 21.75, y: 22.7, heading_deg: 90}, room: room_03}
  - {name: bay_04, kind: bed_bay, pose: {x: 26.82, y: 22.7, heading_deg: 90}, room: room_04}
  - {name: bay_05, kind: bed_bay, pose: {x: 31.89, y: 22.7, heading_deg: 90}, room: room_05}
  - {name: bay_06, kind: bed_bay, pose: {x: 36.96, y: 22.7, heading_deg: 90}, room: room_06}
  - {name: bay_07, kind: bed_bay, pose: {x: 42.03, y: 22.7, heading_deg: 90}, room: room_07}
  - {name: bay_08, kind: bed_bay, pose: {x: 47.1, y: 22.7, heading_deg: 90}, room: room_08}
  - {name: bay_09, kind: bed_bay, pose: {x: 52.17, y: 22.7, heading_deg: 90}, room: room_09}
  - {name: bay_10, kind: bed_bay, pose: {x: 57.24, y: 22.7, heading_deg: 90}, room: room_10}
  - {name: bay_11, kind: bed_bay, pose: {x: 11.61, y: 2.3, heading_deg: -90}, room: room_11}
  - {name: bay_12, kind: bed_bay, pose: {x: 16.68, y: 2.3, heading_deg: -90}, room: room_12}
  - {name: bay_13, kind: bed_bay, pose: {x: 21.75, y: 2.3, heading_deg: -90}, room: room_13}
  - {name: bay_14, kind: bed_bay, pose: {x: 26.82, y: 2.3, heading_deg: -90}, room: room_14}
  - {name: bay_15, kind: bed_bay, pose: {x: 31.89, y: 2.3, heading_deg: -90}, room: room_15}
  - {name: bay_16, kind: bed_bay, pose: {x: 36.96, y: 2.3, heading_deg: -90}, room: room_16}
  - {name: bay_17, kind: bed_bay, pose: {x: 42.03, y: 2.3, heading_deg: -90}, room: room_17}
  - {name: bay_18, kind: bed_bay, pose: {x: 47.1, y: 2.3, heading_deg: -90}, room: room_18}
  - {name: bay_19, kind: bed_bay, pose: {x: 52.17, y: 2.3, heading_deg: -90}, room: room_19}
  - {name: bay_20, kind: bed_bay, pose: {x: 57.24, y: 2.3, heading_deg: -90}, room: room_20}
  - {name: clean_pickup_01, kind: pickup, pose: {x: 11.45, y: 11.7, heading_deg: -90}, room: clean_supply}
  - {name: clean_pickup_02, kind: pickup, pose: {x: 13.6, y: 11.7, heading_deg: -90}, room: clean_supply}
  - {name: soiled_dropoff_01, kind: dropoff, pose: {x: 36.25, y: 11.6, heading_deg: 90}, room: soiled_utility}
  - {name: soiled_dropoff_02, kind: dropoff, pose: {x: 38.7, y: 11.6, heading_deg: 90}, room: soiled_utility}
  - {name: lift_a, kind: elevator_lobby, pose: {x: 4.85, y: 16.4, heading_deg: 180}, room: elevator_lobby}
  - {name: lift_b, kind: elevator_lobby, pose: {x: 4.85, y: 8.6, heading_deg: 180}, room: elevator_lobby}
  - {name: radiology, kind: dropoff, pose: {x: -6, y: 12.5, heading_deg: 180}}
  - {name: parking_01, kind: parking, pose: {x: 18.225, y: 15.15, heading_deg: 0},
     approach: [18.225, 17.45]}
  - {name: parking_02, kind: parking, pose: {x: 22.275, y: 15.15, heading_deg: 0},
     approach: [22.275, 17.45]}
  - {name: charger_01, kind: charger, pose: {x: 42.875, y: 15.15, heading_deg: 0},
     approach: [42.875, 17.45]}
  - {name: charger_02, kind: charger, pose: {x: 46.925, y: 15.15, heading_deg: 0},
     approach: [46.925, 17.45]}
  - {name: charger_03, kind: charger, pose: {x: 50.975, y: 15.15, heading_deg: 0},
     approach: [50.975, 17.45]}
  - {name: parking_03, kind: parking, pose: {x: 55.025, y: 15.15, heading_deg: 0},
     approach: [55.025, 17.45]}

# Ceiling ISNs, 2.9 m up, looking down: fov_x 90 deg along their yaw, fov_y 70 deg across;
# on the floor each sees 5.8 m x 4.06 m. Range 6 m, detections 10 Hz, clouds 2 Hz. The six over
# the parking and charger alcoves (isn_03, isn_04, isn_11 to isn_14) have 80 deg across (4.87 m):
# the server localises a robot only where an ISN sees its centre, and robots start at their depot.
isns:
  - {id: isn_01, position: [11.5, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_02, position: [14.821, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_03, position: [18.143, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 80,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_04, position: [21.464, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 80,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_05, position: [24.786, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_06, position: [28.107, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_07, position: [31.429, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_08, position: [34.75, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_09, position: [38.071, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_10, position: [41.393, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_11, position: [44.714, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 80,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_12, position: [48.036, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 80,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_13, position: [51.357, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 80,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_14, position: [54.679, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 80,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_15, position: [58, 17.45, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_16, position: [11.5, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_17, position: [14.821, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_18, position: [18.143, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_19, position: [21.464, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_20, position: [24.786, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_21, position: [28.107, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_22, position: [31.429, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_23, position: [34.75, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_24, position: [38.071, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_25, position: [41.393, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_26, position: [44.714, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_27, position: [48.036, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_28, position: [51.357, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_29, position: [54.679, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_30, position: [58, 7.25, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_31, position: [33, 10, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_32, position: [33, 12.2, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_33, position: [33, 14.4, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_34, position: [58.5, 10, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_35, position: [58.5, 12.2, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_36, position: [58.5, 14.4, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_37, position: [-6, 12.5, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_38, position: [-3.4, 12.5, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_39, position: [-0.8, 12.5, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_40, position: [1.8, 12.5, 2.9], yaw_deg: 0, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_41, position: [4.75, 8.4, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_42, position: [4.75, 11.2, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_43, position: [4.75, 14, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_44, position: [4.75, 16.8, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_45, position: [7.35, 8.4, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_46, position: [7.35, 11.2, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_47, position: [7.35, 14, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
  - {id: isn_48, position: [7.35, 16.8, 2.9], yaw_deg: 90, fov_x_deg: 90, fov_y_deg: 70,
     range: 6, detection_rate: 10, cloud_rate: 2}
