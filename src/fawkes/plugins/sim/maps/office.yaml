# The default demo world: an office floor of 20 m x 15 m (format: fawkes.plugins._demo.map).
# A corridor runs west-east through the middle (y 6..8.5); three rooms lie south of it
# (office, kitchen, lab) and three north of it (office, meeting room, workshop), each reached
# through a door of about 1 m. Lengths in metres, angles in radians, X east, Y north.
name: office
frame: map
bounds: [0.0, 0.0, 20.0, 15.0]
wall_thickness: 0.15

walls:
  # outer walls
  - [0.0, 0.0, 20.0, 0.0]
  - [20.0, 0.0, 20.0, 15.0]
  - [20.0, 15.0, 0.0, 15.0]
  - [0.0, 15.0, 0.0, 0.0]
  # south side of the corridor, doors at x 2.4..3.6, 9.4..10.6, 16.4..17.6
  - [0.0, 6.0, 2.4, 6.0]
  - [3.6, 6.0, 9.4, 6.0]
  - [10.6, 6.0, 16.4, 6.0]
  - [17.6, 6.0, 20.0, 6.0]
  # north side of the corridor, doors at x 1.9..3.1, 7.9..9.1, 14.9..16.1
  - [0.0, 8.5, 1.9, 8.5]
  - [3.1, 8.5, 7.9, 8.5]
  - [9.1, 8.5, 14.9, 8.5]
  - [16.1, 8.5, 20.0, 8.5]
  # south rooms; a door between kitchen and lab at y 2.0..3.2
  - [6.5, 0.0, 6.5, 6.0]
  - [13.5, 0.0, 13.5, 2.0]
  - [13.5, 3.2, 13.5, 6.0]
  # north rooms; a door between meeting room and workshop at y 11.4..12.6
  - [5.5, 8.5, 5.5, 15.0]
  - [12.5, 8.5, 12.5, 11.4]
  - [12.5, 12.6, 12.5, 15.0]

obstacles:
  # south-west office: two desks
  - [[0.5, 0.5], [2.5, 0.5], [2.5, 1.3], [0.5, 1.3]]
  - [[4.0, 0.5], [6.0, 0.5], [6.0, 1.3], [4.0, 1.3]]
  # kitchen: counter and table
  - [[7.5, 0.3], [12.5, 0.3], [12.5, 0.9], [7.5, 0.9]]
  - [[9.2, 2.8], [10.8, 2.8], [10.8, 4.0], [9.2, 4.0]]
  # lab: shelf and a crate
  - [[18.8, 0.5], [19.6, 0.5], [19.6, 5.0], [18.8, 5.0]]
  - [[15.0, 4.2], [16.0, 4.2], [16.0, 5.2], [15.0, 5.2]]
  # corridor pillars
  - [[5.85, 7.1], [6.15, 7.1], [6.15, 7.4], [5.85, 7.4]]
  - [[12.85, 7.1], [13.15, 7.1], [13.15, 7.4], [12.85, 7.4]]
  # north-west office: desk
  - [[0.5, 13.8], [3.0, 13.8], [3.0, 14.6], [0.5, 14.6]]
  # meeting room: table
  - [[7.5, 11.0], [10.5, 11.0], [10.5, 12.8], [7.5, 12.8]]
  # workshop: workbench and a column
  - [[14.0, 13.8], [19.0, 13.8], [19.0, 14.6], [14.0, 14.6]]
  - [[16.8, 10.8], [17.2, 10.8], [17.2, 11.2], [16.8, 11.2]]

# Only in the simulated world, not on the map the robot plans with: a parcel left in the
# corridor, which the navigator has to get around using its laser.
unmapped_obstacles:
  - [[10.9, 7.3], [11.5, 7.3], [11.5, 7.9], [10.9, 7.9]]

start: [2.0, 7.25, 0.0]

places:
  corridor_west: [1.5, 7.25, 0.0]
  corridor_east: [18.5, 7.25, 3.1416]
  office_south: [3.0, 3.0, -1.5708]
  kitchen: [10.0, 2.0, -1.5708]
  lab: [16.5, 2.5, 0.0]
  office_north: [2.7, 11.5, 1.5708]
  meeting_room: [9.0, 9.8, 1.5708]
  workshop: [16.0, 12.0, 0.0]
