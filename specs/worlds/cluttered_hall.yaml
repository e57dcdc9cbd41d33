# A hall with boxes and pillars scattered between the start and the goal. Every gap between
# two obstacles, or an obstacle and a wall, is at least 55 cm: more than the 38 cm circle the
# 23 x 30 cm robot sweeps when it pivots.
name: cluttered-hall
size: [400, 640]
obstacles:
  - {box: [150, 150, 230, 190]}     # straight ahead of the start
  - {box: [55, 250, 115, 300]}
  - {box: [290, 240, 340, 300]}
  - {polygon: [[180, 330], [215, 345], [200, 380], [165, 365]]}   # a crate turned on its side
  - {box: [60, 420, 110, 460]}      # pillars
  - {box: [250, 410, 290, 450]}
  - {box: [160, 490, 210, 520]}     # just before the goal
landmarks:
  - {id: 1, at: [200, 50]}
  - {id: 2, at: [200, 590], wide_radius: 140, short_radius: 20}
start: {at: [200, 50], heading: 0}
mission:
  route: [1, 2]
  bearings: {"1-2": 0}
# yaml-language-server: $schema=../../pfc/schemas/world.schema.json
