# yaml-language-server: $schema=../../pfc/schemas/scenario.schema.json
# What specs/quadruped.pf must do, tick by tick, on its compiled controller: `pfc test
# specs/quadruped.pf`. Every expected value is worked out by hand from the spec's text (its
# vectors, guards and Table 1) and the paper's method (docs/language.md), not copied from a run.
# Readings: distances in cm (or a level name: `near` is the middle of its band), the compass
# bearing in degrees, each receiver null or {beam, id}. Receivers report only the current
# leg's target landmark (docs/language.md, "Event modes and the mission"): here landmark 2.

mission:
  route: [1, 2]
  bearings: {"1-2": 0}

readings:
  # every distance far (80 cm), heading on the leg's bearing, no landmark: DESIGN.md sec. 5
  clear: {dist: [80, 80, 80, 80, 80, 80, 80, 80], heading: 0, ir: [null, null, null, null, null, null, null]}
  # three receivers under the narrow beam of landmark 2 (LMnavi's Goal: "3 or more receivers")
  over_goal:
    dist: [80, 80, 80, 80, 80, 80, 80, 80]
    heading: 0
    ir: [null, null, {beam: short, id: 2}, {beam: short, id: 2}, {beam: short, id: 2}, null, null]

scenarios:
  # Avoid in Avoid: F 6, FL 2, FR 2, L 0, R 0, rear -10; Compass in Lead, the leg dead ahead:
  # F 10, FL/FR 5 (within 45), L/R 3 (within 90); LMnavi None: 0. F = 16, FL = FR = 7, L = R = 3,
  # the rear -10 (eq. 1: a negative vetoes). Equal strides: F's own row, GoForward.
  - name: the way clear ahead walks forward
    steps:
      - reading: clear
        expect:
          direction: F
          behavior: GoForward
          mode: Blindness
          states: {Avoid: Avoid, Compass: Lead, LMnavi: None}
          potential: {F: 16, FL: 7, L: 3, B: -10}
          strides: [5, 5]
          events: []

  # The paper's worked example (sec. 3.4, Table 1): direction F with the right stride much
  # larger than the left gives row 4 + 2 = 6, LeftTurn. left - right = 2 - 6 = -4: the spec's
  # `right_much .. -3`, shift 2.
  - name: "paper's example: F with the right stride much larger turns left"
    start: {strides: [2, 6]}
    steps:
      - reading: clear
        expect: {direction: F, behavior: LeftTurn, strides: [2, 6]}

  # The other shifts of Table 1 on the same F: right_slightly (-2 .. -1) +1 -> row 5, GoHold;
  # left_slightly (1 .. 2) -1 -> row 3, GoHold; left_much (3 ..) -2 -> row 2, RightTurn.
  - name: "Table 1: F with the right stride slightly larger holds"
    start: {strides: [4, 5]}
    steps:
      - reading: clear
        expect: {direction: F, behavior: GoHold}
  - name: "Table 1: F with the left stride slightly larger holds"
    start: {strides: [6, 4]}
    steps:
      - reading: clear
        expect: {direction: F, behavior: GoHold}
  - name: "Table 1: F with the left stride much larger turns right"
    start: {strides: [8, 3]}
    steps:
      # RightTurn { right -1 } takes the right stride from 3 to 2 (the spec's commands)
      - reading: clear
        expect: {direction: F, behavior: RightTurn, strides: [8, 3]}
      - reading: clear
        expect: {strides: [8, 2]}

  # Front blocked (sec. 3.1, Fig. 7's Rotate): dist[3], the front ray, reads near (25 cm).
  # Avoid -> RotateLeft (dist[3] <= near; RotateRight's second half fails: both front corners
  # far). RotateLeft: L 6, BL 4, FL 2, F -5, FR -5, R -5, BR -5, B -10, and dist[3] <= near
  # vetoes F, FL, FR (its guards) with -5. With the compass: L = 6 + 3 = 9 is the largest;
  # L's row in Table 1 is LeftRotate, a pivot.
  - name: front blocked, it pivots left
    steps:
      - reading: clear
        dist[3]: near
        expect:
          states: {Avoid: RotateLeft}
          direction: L
          behavior: LeftRotate
          potential: {L: 9, BL: 4, F: -10, FL: -5}

  # The same, with the left front corner (dist[4], 30 degrees) at mid and the right one far:
  # RotateRight (its guard: dist[4] <= mid and dist[2] >= far). R = 6 + 3 = 9: RightRotate.
  - name: front blocked and something to the left, it pivots right
    steps:
      - reading: clear
        dist[3]: near
        dist[4]: mid
        expect: {states: {Avoid: RotateRight}, direction: R, behavior: RightRotate, potential: {R: 9}}

  # Something within danger ahead (dist[3] at 12 cm, danger < 15): Urgent (sec. 3.1; here on
  # any of the front three). Urgent: B 5, else -5; the compass's positives cannot lift a
  # veto, so only B is positive: it backs, GoBack (a fixed row). Then, the front clear again,
  # Urgent may only go to Rotate (`assert Urgent only -> RotateLeft, RotateRight`).
  - name: danger ahead, Urgent backs off, then rotates
    steps:
      - reading: clear
        dist[3]: danger
        expect: {states: {Avoid: Urgent}, direction: B, behavior: GoBack, potential: {B: 5, F: -5}}
      - reading: clear
        expect: {states: {Avoid: RotateLeft}, behavior: LeftRotate}

  # Danger ahead and the rear ray near: Urgent's `B VETO when dist[7] <= near` adds -5 to B
  # (5 ⊕ -5 = -5, eq. 1): every F(i) is negative, so the robot stops (no direction, Stop).
  - name: danger ahead and behind, it stops
    steps:
      - reading: clear
        dist[3]: danger
        dist[7]: near
        expect: {states: {Avoid: Urgent}, direction: null, behavior: Stop}

  # A landmark's wide beam on the centre receiver (sec. 3.3): Blindness -> Found (`any ir !=
  # none`), Compass off. LMnavi None -> Wide; its peak at the receiver's direction (ir[3]
  # guards F): F 10, FL/FR 3. F = 6 + 10 = 16 (Avoid and LMnavi only).
  - name: a landmark seen switches to Found
    steps:
      - reading: clear
        ir[3]: {beam: wide, id: 2}
        expect: {mode: Found, states: {LMnavi: Wide}, direction: F, potential: {F: 16, FL: 5}}
      # lost again: Found -> Blindness when all ir == none; LMnavi Wide -> None
      - reading: clear
        expect: {mode: Blindness, states: {LMnavi: None}, potential: {F: 16}}

  # Landmark 1 is not the current leg's target (2): the receivers read none for it.
  - name: a landmark that is not the target is not seen
    steps:
      - reading: clear
        ir[3]: {beam: wide, id: 1}
        expect: {mode: Blindness, states: {LMnavi: None}}

  # Goal (sec. 3.1, Fig. 8): 3 receivers on the narrow beam. Tick 1: None -> Short (None has
  # no way to Goal); tick 2: Short -> Goal, every direction VETO: Stop. Held 2 ticks, Goal
  # emits `goal` with the landmark's ID (tick 3); 2 is the final landmark, so the mission
  # emits `complete` and the robot stops. Tick 4: the mode takes the previous tick's `goal`:
  # Found -> Arrival (only LMnavi on).
  - name: three receivers on the narrow beam reach the goal
    steps:
      - reading: over_goal
        expect: {mode: Found, states: {LMnavi: Short}, direction: F}
      - reading: over_goal
        expect: {states: {LMnavi: Goal}, direction: null, behavior: Stop, events: []}
      - reading: over_goal
        expect: {events: [goal, complete], behavior: Stop}
      - reading: over_goal
        expect: {mode: Arrival, behavior: Stop}
