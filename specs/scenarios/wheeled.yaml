# yaml-language-server: $schema=../../pfc/schemas/scenario.schema.json
# What specs/wheeled.pf must do on its compiled controller: `pfc test specs/wheeled.pf`. Its
# arbiter is subsumption: the first active module in the priority list decides alone
# (docs/language.md, "Combination and selection"). Worked out from the spec, not from a run.
# No mission: the spec has no compass or landmark receivers.

readings:
  clear: {dist: [80, 80, 80, 80, 80], back: [80, 80, 80], skim: [80, 80]}

scenarios:
  # Nothing near: Avoid (in Clear) is not active, WallFollow is in Seek (not active), so
  # Wander decides: F 4, L 1, R 1, B 0. Even speeds (3, 3): F's row, Forward.
  - name: nothing in sight, Wander drives forward
    steps:
      - reading: clear
        expect:
          mode: Explore
          decider: Wander
          states: {Avoid: Clear, WallFollow: Seek, Wander: Wander}
          direction: F
          behavior: Forward

  # The corrective shift: left - right = 4 - 3 = 1, `left_faster`, shift +1: F takes row 3,
  # VeerLeft { left -1 }, which evens the speeds; then Forward again on 3, 3.
  - name: a faster left wheel is slowed by veering left
    start: {strides: [4, 3]}
    steps:
      - reading: clear
        expect: {direction: F, behavior: VeerLeft, strides: [4, 3]}
      - reading: clear
        expect: {behavior: Forward, strides: [3, 3]}

  # The left wall at mid (35 cm): WallFollow Seek -> Follow (`wall == mid`), active, and it
  # decides before Wander: F 6, Forward.
  - name: a wall at the left is followed
    steps:
      - reading: clear
        dist[0]: mid
        expect: {decider: WallFollow, states: {WallFollow: Follow}, direction: F, behavior: Forward}

  # The front sensor near: Avoid Clear -> TurnRight (nothing touching, nothing at the right
  # front, so neither a Back state nor TurnLeft), and Avoid is active (`any front3 <= near`):
  # it decides alone, R 6 over L 3 (F vetoed), R's row: SpinRight.
  - name: front blocked, Avoid spins right
    steps:
      - reading: clear
        dist[2]: near
        expect: {decider: Avoid, states: {Avoid: TurnRight}, direction: R, behavior: SpinRight}

  # All three front sensors near for 3 ticks: Explore -> Trapped (only Avoid on). Not before.
  - name: a dead end for three ticks is Trapped
    steps:
      - reading: clear
        dist: [80, near, near, near, 80]
        ticks: 2
        expect: {mode: Explore}
      - reading: clear
        dist: [80, near, near, near, 80]
        expect: {mode: Trapped, decider: Avoid, behavior: SpinRight}

  # Blocked ahead with the left sensor within touch: a dead end (forward and both spins
  # forbidden), Avoid -> BackRight (BackLeft wants the right side blocked): B 5, else VETO.
  # B is a fixed row: Reverse.
  - name: blocked ahead and touching, it reverses
    steps:
      - reading: clear
        dist[2]: near
        dist[0]: touch
        expect: {states: {Avoid: BackRight}, direction: B, behavior: Reverse}
