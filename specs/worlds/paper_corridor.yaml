# Modelled on the paper's experiment (sec. 4.2, Fig. 9): a corridor with staggered obstacles,
# a landmark at the start and one at the goal with an obstacle near it. Sizes are ours.
name: paper-corridor
size: [200, 900]
obstacles:
  - {box: [0, 250, 80, 290]}        # the first obstacle, on the left
  - {box: [120, 480, 200, 520]}     # the second, on the right
  - {box: [60, 740, 125, 770]}      # near the goal, slightly left of it
landmarks:
  - {id: 1, at: [100, 40]}
  - {id: 2, at: [100, 860], wide_radius: 150, short_radius: 20}
start: {at: [100, 40], heading: 0}
mission:
  route: [1, 2]
  bearings: {"1-2": 0}
# yaml-language-server: $schema=../../pfc/schemas/world.schema.json
