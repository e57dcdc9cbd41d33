# The classic local minimum of potential methods: a U open towards the robot, with the goal
# straight behind it. Pulled straight at the goal, the robot walks into the U.
name: u-trap
size: [400, 600]
walls:
  - [[110, 280], [110, 380], [290, 380], [290, 280]]
landmarks:
  - {id: 1, at: [200, 60]}
  - {id: 2, at: [200, 540]}
start: {at: [200, 60], heading: 0}
mission:
  route: [1, 2]
  bearings: {"1-2": 0}
# yaml-language-server: $schema=../../pfc/schemas/world.schema.json
