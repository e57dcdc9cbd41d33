# yaml-language-server: $schema=../../pfc/schemas/scenario.schema.json
# specs/quadruped.pf in a world, headless (as `pfc sim --headless`): the run must end at the
# goal without touching anything. Paths are relative to this file; the mission is the world's.
scenarios:
  # The paper's claim (sec. 4): PF avoids every obstacle and reaches the final landmark.
  # t_junction: 3 landmarks, a junction to take; about 110 simulated seconds.
  - name: t_junction is reached without a collision
    run:
      world: ../worlds/t_junction.yaml
      seed: 0
      max_time: 300
      expect:
        reached_goal: true
        outcome: goal
        collisions: 0
        min_clearance_cm: {at_least: 1}
