# Two rooms joined by a 70 cm doorway; the goal lies beyond it, beside a pillar, so the robot
# must find the doorway, pass it, and home in on a landmark with an obstacle next to it. The
# doorway is three times the robot's 23 cm width; between the pillar and the landmark's
# narrow beam there is 25 cm of floor.
name: doorway-goal
size: [400, 560]
walls:
  - [[0, 280], [140, 280]]          # the dividing wall, west part
  - [[210, 280], [400, 280]]        # east part: the doorway is x 140 .. 210
obstacles:
  - {box: [225, 430, 265, 470]}     # the pillar beside the goal
landmarks:
  - {id: 1, at: [300, 60]}
  - {id: 2, at: [200, 450], wide_radius: 130, short_radius: 20}
start: {at: [300, 60], heading: 0}
mission:
  route: [1, 2]
  bearings: {"1-2": 345}
# yaml-language-server: $schema=../../pfc/schemas/world.schema.json
