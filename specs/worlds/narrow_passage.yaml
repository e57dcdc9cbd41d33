# A corridor closed by two boxes that leave a 44 cm gap: wide enough for the 23 cm robot,
# narrow enough that both side sensors read near or mid on the way through.
name: narrow-passage
size: [200, 700]
obstacles:
  - {box: [0, 380, 78, 420]}
  - {box: [122, 380, 200, 420]}
landmarks:
  - {id: 1, at: [100, 40]}
  - {id: 2, at: [100, 640]}
start: {at: [100, 40], heading: 0}
mission:
  route: [1, 2]
  bearings: {"1-2": 0}
# yaml-language-server: $schema=../../pfc/schemas/world.schema.json
