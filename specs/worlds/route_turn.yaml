# A route of four landmarks with turns: north along the west side of a hall, east across it,
# then back south; a box stands in the way of each of the first two legs. The narrowest gaps
# (west of the first box, and between the second box and the north wall) are 70 cm, three
# times the robot's 23 cm width and enough for it to pivot (a 23 x 30 cm body turning on the
# spot sweeps a 38 cm circle).
name: route-turn
size: [420, 520]
obstacles:
  - {box: [70, 220, 170, 260]}      # across the first leg: 70 cm of floor to its west
  - {box: [190, 370, 230, 450]}     # on the second leg, 70 cm below the north wall
landmarks:
  - {id: 1, at: [80, 50]}
  - {id: 2, at: [80, 440], wide_radius: 120, short_radius: 20}
  - {id: 3, at: [340, 440], wide_radius: 120, short_radius: 20}
  - {id: 4, at: [340, 90], wide_radius: 120, short_radius: 20}
start: {at: [80, 50], heading: 0}
mission:
  route: [1, 2, 3, 4]
  bearings: {"1-2": 0, "2-3": 90, "3-4": 180}
# yaml-language-server: $schema=../../pfc/schemas/world.schema.json
