# A corridor up to a T-junction, then right to its end: three landmarks, two legs.
name: t-junction
size: [600, 560]
walls:
  - [[250, 0], [250, 450], [0, 450]]
  - [[350, 0], [350, 450], [600, 450]]
landmarks:
  - {id: 1, at: [300, 40]}
  - {id: 2, at: [300, 505], wide_radius: 120, short_radius: 20}
  - {id: 3, at: [555, 505], wide_radius: 120, short_radius: 20}
start: {at: [300, 40], heading: 0}
mission:
  route: [1, 2, 3]
  bearings: {"1-2": 0, "2-3": 90}
# yaml-language-server: $schema=../../pfc/schemas/world.schema.json
