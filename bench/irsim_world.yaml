# ir-sim (PyPI ir-sim 2.12) counterpart of specs/worlds/paper_corridor.yaml for bench/irsim.py.
# Units are metres (pfc's world is in cm): the 200 x 900 cm corridor is 2 x 9 m, its walls are one
# closed linestring obstacle (ir-sim's world boundary is not a wall: rays and collisions ignore it),
# and the three boxes are polygons with world-frame vertices (hence state [0, 0, 0]).
# bench/irsim.py overrides the lidar's beam count and the robot's speed at run time.
world:
  height: 9
  width: 2
  step_time: 0.2              # pfc: PERIOD_MS = 200
  sample_time: 0.2
  offset: [0, 0]
  collision_mode: stop        # ir-sim's default: a colliding robot stops

robot:
  - kinematics: {name: diff}
    shape: {name: circle, radius: 0.15}   # pfc's footprint is 23 x 30 cm
    state: [1.0, 0.4, 1.5707963]          # pfc start (100, 40), heading north (+y)
    goal: [1.0, 8.6, 1.5707963]           # pfc goal landmark (100, 860)
    vel_max: [0.01, 1.0]                  # ~1 cm/s, about pfc's mean speed on this corridor
    behavior: {name: dash}
    sensors:
      - name: lidar2d
        range_min: 0.1                    # pfc's distance sensors: 10-80 cm
        range_max: 0.8
        angle_range: 5.497787             # 2*pi * 7/8: 8 beams 45 deg apart, all round
        number: 8
        noise: false

obstacle:
  - shape: {name: linestring, vertices: [[0, 0], [2, 0], [2, 9], [0, 9], [0, 0]]}
    state: [0, 0, 0]
  - shape: {name: polygon, vertices: [[0.0, 2.5], [0.8, 2.5], [0.8, 2.9], [0.0, 2.9]]}
    state: [0, 0, 0]
  - shape: {name: polygon, vertices: [[1.2, 4.8], [2.0, 4.8], [2.0, 5.2], [1.2, 5.2]]}
    state: [0, 0, 0]
  - shape: {name: polygon, vertices: [[0.6, 7.4], [1.25, 7.4], [1.25, 7.7], [0.6, 7.7]]}
    state: [0, 0, 0]
