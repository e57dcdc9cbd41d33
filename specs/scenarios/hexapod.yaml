# yaml-language-server: $schema=../../pfc/schemas/scenario.schema.json
# What specs/hexapod.pf must do on its compiled controller: `pfc test specs/hexapod.pf`. The
# expected values are worked out from the spec's vectors, guards and table (and the method of
# docs/language.md), not copied from a run.

mission:
  route: [1, 2]
  bearings: {"1-2": 0}

readings:
  clear:
    dist: [80, 80, 80, 80, 80, 80, 80, 80]
    skim: [80, 80]
    heading: 0
    ir: [null, null, null, null, null, null, null]

scenarios:
  # Mode Explore: Avoid, Compass, Beacon on. Avoid in Cruise: F 6, FL/FR 3, L/R 1, rear -10;
  # Compass in Lead: F 10, FL/FR 6 (within 45), L/R 2 (within 90); Beacon in Searching: 0.
  # F = 16, FL = FR = 9, L = R = 3. Balanced strides (3, 3): F's row, Walk.
  - name: the way clear ahead walks
    steps:
      - reading: clear
        expect:
          mode: Explore
          states: {Avoid: Cruise, Compass: Lead, Beacon: Searching}
          direction: F
          behavior: Walk
          potential: {F: 16, FL: 9, FR: 9, L: 3, BL: -10}

  # The corrective shift: left - right = 2 - 4 = -2, `right_longer`, shift -1: F takes row 0,
  # BearRight { right -1 }, which evens the strides (the spec's table comment).
  - name: a longer right stride is evened by bearing right
    start: {strides: [2, 4]}
    steps:
      - reading: clear
        expect: {direction: F, behavior: BearRight, strides: [2, 4]}
      # strides 2, 3 now: still right_longer, BearRight again
      - reading: clear
        expect: {behavior: BearRight, strides: [2, 3]}
      # 2, 2: balanced, and Walk (`left +1, right +1, shorter +1`)
      - reading: clear
        expect: {behavior: Walk, strides: [2, 2]}

  # Blocked ahead: dist[3] near (25 cm; not touch, so no corner is against anything).
  # Cruise -> TurnLeft (the left corner and the left side are clear, so not TurnRight).
  # TurnLeft: BL 8, L 6, F -5, FR -5, R -5, BR -5, B -10, else 0 (FL); `each walk <= near`
  # vetoes dist[3]'s F, FL, FR. With the compass: L = 6 + 2 = 8, BL = 8 + 0 = 8: a tie, and
  # ties go to the direction nearest the front, L. L is fixed: PivotLeft.
  - name: front blocked, it pivots left (a tie goes nearest the front)
    steps:
      - reading: clear
        dist[3]: near
        expect:
          states: {Avoid: TurnLeft}
          direction: L
          behavior: PivotLeft
          potential: {L: 8, BL: 8, F: -10, FL: -5}

  # The light curtain (skim) near: `each skim <= near: VETO` forbids F, FL, FR, L, R, BL and
  # BR; Cruise -> BackRight (skim near holds both halves of its guard, and the exception does
  # not: the left corner is far). BackRight: B 5, else VETO: it steps back (B, StepBack).
  - name: something in the light curtain, it steps back
    steps:
      - reading: clear
        skim[0]: near
        expect: {states: {Avoid: BackRight}, direction: B, behavior: StepBack}

  # Explore -> Approach when any ir != none for SETTLE (2) ticks: not on the first tick seen.
  # Beacon goes to Homing at once (no `for`).
  - name: a landmark seen for two ticks switches to Approach
    steps:
      - reading: clear
        ir[3]: {beam: wide, id: 2}
        expect: {mode: Explore, states: {Beacon: Homing}}
      - reading: clear
        ir[3]: {beam: wide, id: 2}
        expect: {mode: Approach, direction: F}
