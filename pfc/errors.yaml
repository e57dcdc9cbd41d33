# The stable codes of pfc's diagnostics: for each, a title (docs/errors.md lists it), a longer
# explanation (`pfc explain CODE`), an example spec that gets the diagnostic and the same with
# the mistake fixed. tests/test_explain.py checks every example: the error example is checked on
# top of `prelude` (a declaration in it replaces the prelude's of the same kind and name; a
# `kind: world` example is a world file instead, a `kind: hardware` one a profile for the prelude's robot,
# a `kind: scenario` one a scenario file for it) and must produce its code, the fix must not.
prelude: |
  const GO = 6

  robot mini {
      directions { F 0, L 90, B 180, R 270 }
      potential -10 .. 10
      stride 1 .. 4 start 2 2
      period 100 ms
      stride_diff {
          rightward .. -1,
          equal 0,
          leftward 1 ..
      }
      body {
          width 20
          length 20
          track 16
          travel 0.5
      }
      command Forward { gait crawl forward, left +1, right +1 }
      command Back { gait crawl backward }
      command SpinLeft { gait rotate left 45 }
      command SpinRight { gait rotate right 45 }
  }

  sensor dist: distance[3] cm {
      at     90  0 -90
      guards  L  F   R
      levels { near < 20, mid < 40, far }
  }

  module Avoid uses dist {
      always { each dist <= near: -5 }
      state Clear initial {
          F GO, B -10, else 0
          -> Blocked when dist[1] <= near
      }
      state Blocked {
          L 4, R 3, F -5, B -10
          -> Clear when dist[1] >= far
      }
  }

  mode Run initial {
      on Avoid
  }

  arbiter potential

  table {
      R SpinRight
      F Forward
      L SpinLeft
      shift rightward 1, equal 0, leftward -1
      fixed B Back
  }
codes:
  E0001:
    title: a file cannot be read
    text: |-
      The spec, or a file it imports, does not exist, is a directory or a device, is too large, or
      cannot be opened. An `import` path is read relative to the importing file.
    error: |
      import "missing.pf"
    fix: |
      import "common.pf"     # a file beside this one
  E0002:
    title: the file is not UTF-8
    text: |-
      pfc reads specs and YAML files as UTF-8. A file saved in another encoding (Latin-1, say) has a
      byte that is not UTF-8; the diagnostic points at it.
    error: "# Gr\xF6\xDFe: 20 cm\nconst SIZE = 20\n"
    fix: "# Gr\xF6\xDFe: 20 cm\nconst SIZE = 20\n"
    encoding: latin-1
    note: The error example is saved as Latin-1, the fix as UTF-8.
  E0003:
    title: import cycle
    text: |-
      Files import each other in a circle (here, `example.pf` imports itself). Each file is read
      once however often it is imported, but a cycle is always a mistake: move the shared
      declarations into a file both import.
    error: |
      import "example.pf"     # in example.pf
    fix: |
      import "common.pf"
  E0101:
    title: unexpected word or symbol
    text: |-
      The parser met a token it cannot take at that point; the message says what it expected there.
      Common causes: a colon after a direction (`F: 3`; the syntax is `F 3`), a number where a level
      name belongs (`dist[1] > 20`; compare with a level: `dist[1] > near`), a missing `}`.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= 20 }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0102:
    title: unexpected character
    text: |-
      A character that no token of the language starts with: `//` comments (comments start with
      `#`), single quotes (file names are in double quotes), non-ASCII letters in names.
    error: |
      const SLOW = 2   // cm per period
    fix: |
      const SLOW = 2   # cm per period
  E0103:
    title: unexpected end of file
    text: The file ends inside a declaration, often because a `}` is missing.
    error: |
      const SLOW =
    fix: |
      const SLOW = 2
  E0104:
    title: a block is not closed
    text: |-
      A top-level keyword (`module`, `mode`, `table`, ...) starts a line while a `{` opened earlier is
      still open: the `}` of the block before it is missing.
    error: |
      module Avoid uses dist {
          F 6, else 0

      assert never selects each dist <= near
    fix: |
      module Avoid uses dist {
          F 6, else 0
      }

      assert never selects each dist <= near
  E0105:
    title: beyond pfc's limits
    text: |-
      A number has more than 100 digits, or an expression is nested more than 200 levels deep.
      Neither is a real spec; both would make later stages slow or fail.
    error: |
      const BIG = 10000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000
    fix: |
      const BIG = 10
  E0107:
    title: a keyword used as a direction
    text: |-
      A reserved word (`always`, `priority`, `state`, ...) stands where a direction entry
      `NAME value` would be. Only words the robot declares in `directions` name directions.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near for 2 ticks always 1 }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near for 2 ticks }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  W0101:
    title: invisible bidirectional control character
    text: |-
      A comment or import path holds a character that reorders how the line is displayed (U+202A to
      U+202E, U+2066 to U+2069, ...): the line can read differently on screen from how pfc reads it.
      It is an error with `--strict`, and everywhere else in the text.
    error: "const SLOW = 2   # cm \u202Eper period\n"
    fix: |
      const SLOW = 2   # cm per period
  E0201:
    title: unknown constant
    text: A name stands where a number belongs, and no `const` declares it.
    error: |
      module Avoid uses dist { F FAST, else 0 }
    fix: |
      const FAST = 6
      module Avoid uses dist { F FAST, else 0 }
  E0202:
    title: unknown direction
    text: |-
      A direction name that the robot's `directions` does not declare (in a vector, `guards`, the
      table, a property, a bearing comparison).
    error: |
      module Avoid uses dist { FF 6, else 0 }
    fix: |
      module Avoid uses dist { F 6, else 0 }
  E0203:
    title: unknown sensor
    text: |-
      A module's `uses`, a selection, `bearing()`, `id()` or the mission names a sensor (or group)
      that is not declared. A misspelt name in `uses` is reported once: the module's reads of its
      sensors are not judged until it is fixed.
    error: |
      module Avoid uses dsit {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0204:
    title: unknown module
    text: |-
      A mode's `on`, the subsumption list or a `MODULE in STATE` test names a module that is not
      declared.
    error: |
      mode Run initial { on Avoid, Compas }
    fix: |
      mode Run initial { on Avoid }
  E0205:
    title: unknown state
    text: |-
      A transition, an `assert ... only ->` or a `MODULE in STATE` test names a state the module
      does not declare.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Claer when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0206:
    title: unknown mode
    text: A mode transition goes to a mode that is not declared.
    error: |
      mode Run initial { on Avoid  -> Hlat when all dist <= near }
      mode Halt { on Avoid  -> Run when any dist >= far }
    fix: |
      mode Run initial { on Avoid  -> Halt when all dist <= near }
      mode Halt { on Avoid  -> Run when any dist >= far }
  E0207:
    title: unknown event
    text: |-
      A mode transition (`-> M on EVENT`) or the mission's `advance on` waits for an event that no
      module emits (the mission itself emits `leg` and `complete`).
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  emit blocked  -> Clear when dist[1] >= far }
      }
      mode Run initial { on Avoid  -> Run on blokced }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  emit blocked  -> Clear when dist[1] >= far }
      }
      mode Run initial { on Avoid  -> Run on blocked }
  E0208:
    title: unknown command
    text: The decision table names a command the robot does not declare (`Stop` is built in).
    error: |
      table {
          R SpinRight
          F Froward
          L SpinLeft
          shift rightward 1, equal 0, leftward -1
          fixed B Back
      }
    fix: |
      table {
          R SpinRight
          F Forward
          L SpinLeft
          shift rightward 1, equal 0, leftward -1
          fixed B Back
      }
  E0209:
    title: unknown stride class
    text: The table's `shift` names a class the robot's `stride_diff` does not declare.
    error: |
      table {
          R SpinRight
          F Forward
          L SpinLeft
          shift rightward 1, equal 0, leftwards -1
          fixed B Back
      }
    fix: |
      table {
          R SpinRight
          F Forward
          L SpinLeft
          shift rightward 1, equal 0, leftward -1
          fixed B Back
      }
  E0210:
    title: unknown level
    text: |-
      A comparison names a level the sensor does not have. Distance sensors have the levels their
      `levels { ... }` declares, landmark receivers `none`, `wide` and `short`.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= close }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0211:
    title: declared twice
    text: |-
      A name is declared twice in its namespace (constants, sensors and groups share one; modules,
      modes, states of a module, directions, commands, levels, stride classes each have their own),
      or one entry is given twice: a direction in a vector or the table, a body entry, a module in a
      mode's `on` list.
    error: |
      const SLOW = 2
      const SLOW = 3
    fix: |
      const SLOW = 2
      const FAST = 3
  E0212:
    title: a module reads a sensor it does not use
    text: 'Modules are independent: a module reads only the sensors its `uses` lists.'
    error: |
      sensor rear: distance[1] cm { at 180  guards B  levels { near < 20, far } }
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when rear[0] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      sensor rear: distance[1] cm { at 180  guards B  levels { near < 20, far } }
      module Avoid uses dist, rear {
          state Clear initial { F 6, else 0  -> Blocked when rear[0] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0213:
    title: a reserved name
    text: |-
      `Stop` is the built-in fail-safe command (the run loop sends it when it loses its sensors or is
      told to quit), so a spec cannot declare it; and the robot's name must be able to name the
      compiled Python package.
    error: |
      robot mini {
          directions { F 0, L 90, B 180, R 270 }
          potential -10 .. 10
          stride 1 .. 4 start 2 2
          stride_diff { rightward .. -1, equal 0, leftward 1 .. }
          body { width 20, length 20, track 16, travel 0.5 }
          command Forward { gait crawl forward, left +1, right +1 }
          command Stop { gait stop }
          command Back { gait crawl backward }
          command SpinLeft { gait rotate left 45 }
          command SpinRight { gait rotate right 45 }
      }
    fix: |
      robot mini {
          directions { F 0, L 90, B 180, R 270 }
          potential -10 .. 10
          stride 1 .. 4 start 2 2
          stride_diff { rightward .. -1, equal 0, leftward 1 .. }
          body { width 20, length 20, track 16, travel 0.5 }
          command Forward { gait crawl forward, left +1, right +1 }
          command Halt { gait stop }
          command Back { gait crawl backward }
          command SpinLeft { gait rotate left 45 }
          command SpinRight { gait rotate right 45 }
      }
  E0214:
    title: unknown entry or unit
    text: A robot's `body` takes `width`, `length`, `track` and `travel`; a `period` is in `ms` or `s`.
    error: |
      robot mini {
          directions { F 0, L 90, B 180, R 270 }
          potential -10 .. 10
          stride 1 .. 4 start 2 2
          stride_diff { rightward .. -1, equal 0, leftward 1 .. }
          body { width 20, length 20, trak 16, travel 0.5 }
          command Forward { gait crawl forward, left +1, right +1 }
          command Back { gait crawl backward }
          command SpinLeft { gait rotate left 45 }
          command SpinRight { gait rotate right 45 }
      }
    fix: |
      robot mini {
          directions { F 0, L 90, B 180, R 270 }
          potential -10 .. 10
          stride 1 .. 4 start 2 2
          stride_diff { rightward .. -1, equal 0, leftward 1 .. }
          body { width 20, length 20, track 16, travel 0.5 }
          command Forward { gait crawl forward, left +1, right +1 }
          command Back { gait crawl backward }
          command SpinLeft { gait rotate left 45 }
          command SpinRight { gait rotate right 45 }
      }
  E0215:
    title: a tune range that cannot hold its constant
    text: |-
      `const NAME = VALUE tune LO .. HI step S` lets `pfc tune` give the constant any of LO, LO + S,
      ..., HI. The range must hold at least two values, end on its grid (HI - LO a multiple of S)
      and hold VALUE, so that the spec as written is one of the candidates.
    error: |
      const GO = 6 tune 8 .. 12
    fix: |
      const GO = 6 tune 2 .. 10 step 2
  E0301:
    title: a number out of its range
    text: |-
      A value lies outside what it may be: a potential outside the robot's `potential` range, an
      angle outside 0 .. 359, a rotation outside 1 .. 180 degrees, a tick count below 1, a negative
      priority, a body size outside 0 .. 1000 cm, a shift that leaves the table.
    error: |
      module Avoid uses dist { F 14, else 0 }
    fix: |
      module Avoid uses dist { F 10, else 0 }
  E0302:
    title: an index or count out of range
    text: |-
      `S[i]` selects element i of S, counted from 0; `count(...) >= N` can never hold for N above the
      number of elements.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[3] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0303:
    title: the wrong kind of sensor
    text: |-
      The construct needs another kind of sensor: levels are compared on distance sensors and
      landmark receivers, `bearing()` reads a compass or receivers, `id()` reads receivers, the
      mission names a landmark sensor and a compass, a compass has no elements, counts or `guards`.
    error: |
      sensor heading: compass deg
      module Avoid uses dist, heading {
          state Clear initial { F 6, else 0  -> Blocked when heading <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      sensor heading: compass deg
      module Avoid uses dist, heading {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0304:
    title: element counts disagree
    text: |-
      A sensor's `at` angles, `from` points and `guards` give one entry per element; a group's
      `guards` one per element it selects.
    error: |
      sensor rear: distance[1] cm { at 180 0  guards B  levels { near < 20, far } }
    fix: |
      sensor rear: distance[1] cm { at 180  guards B  levels { near < 20, far } }
  E0305:
    title: several elements compared as one
    text: |-
      A comparison of a selection with several elements must say which: `any`, `all` or `no`, or
      `count(...)`.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when any dist <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0306:
    title: a bearing compared by order
    text: '`bearing(S)` is a direction, not a number: compare it with `==` or `!=`.'
    error: |
      sensor ir: landmark[1] { at 0  guards F }
      module Avoid uses dist, ir {
          state Clear initial { F 6, else 0  -> Blocked when bearing(ir) < F }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      sensor ir: landmark[1] { at 0  guards F }
      module Avoid uses dist, ir {
          state Clear initial { F 6, else 0  -> Blocked when bearing(ir) == F }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0307:
    title: malformed levels
    text: |-
      A distance sensor has at least 2 levels, near to far: each but the last has a threshold
      (`near < 20`), the thresholds increase, the last has none (it is everything beyond).
    error: |
      sensor rear: distance[1] cm { at 180  guards B  levels { near < 40, mid < 20, far } }
    fix: |
      sensor rear: distance[1] cm { at 180  guards B  levels { near < 20, mid < 40, far } }
  E0308:
    title: a mounting point off the body
    text: |-
      Each element's `from (x, y)` must lie on the body's footprint (x forward, y to the left of its
      centre, in cm).
    error: |
      sensor rear: distance[1] cm { at 180  from (-25, 0)  guards B  levels { near < 20, far } }
    fix: |
      sensor rear: distance[1] cm { at 180  from (-10, 0)  guards B  levels { near < 20, far } }
  E0309:
    title: a group of a group
    text: A group selects elements of a sensor, not of another group.
    error: |
      group front = dist[1..2]
      group ahead = front[0]
    fix: |
      group front = dist[1..2]
      group ahead = dist[1]
  E0401:
    title: a required part is missing
    text: |-
      A declaration lacks a part it needs: the spec a `robot` or a `table`, the robot its
      `potential`, `stride`, `stride_diff` or a direction at angle 0, a body its sizes, a command its
      gait, a distance sensor its element count, `arbiter subsumption` its list, `bearing(compass)`
      the `mission`.
    error: |
      sensor rear: distance cm { at 180  guards B  levels { near < 20, far } }
    fix: |
      sensor rear: distance[1] cm { at 180  guards B  levels { near < 20, far } }
  E0402:
    title: no initial state or mode
    text: A module with states marks exactly one `initial`, and so do the event modes.
    error: |
      module Avoid uses dist {
          state Clear  { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0403:
    title: a second initial state or mode
    text: Only one state of a module, and one event mode, can be `initial`.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked initial { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0404:
    title: a vector gives no value for a direction
    text: |-
      Every state's vector gives each direction a value, by name or with `else N` (conditional
      entries `DIR V when G` do not count: they apply only in some ticks).
    error: |
      module Avoid uses dist { F 6, B -10 }
    fix: |
      module Avoid uses dist { F 6, B -10, else 0 }
  E0405:
    title: a list leaves something out
    text: |-
      The table maps every direction (a row or a `fixed` mapping), its `shift` names every stride
      class, the subsumption list names every module.
    error: |
      table {
          R SpinRight
          F Forward
          L SpinLeft
          shift rightward 1, equal 0, leftward -1
      }
    fix: |
      table {
          R SpinRight
          F Forward
          L SpinLeft
          shift rightward 1, equal 0, leftward -1
          fixed B Back
      }
  E0406:
    title: stride classes do not cover the differences
    text: |-
      The `stride_diff` classes must hold every possible `left - right` exactly once: no class
      empty, no two holding one difference, no difference left out.
    error: |
      robot mini {
          directions { F 0, L 90, B 180, R 270 }
          potential -10 .. 10
          stride 1 .. 4 start 2 2
          stride_diff { rightward .. -1, equal 1, leftward 1 .. }
          body { width 20, length 20, track 16, travel 0.5 }
          command Forward { gait crawl forward, left +1, right +1 }
          command Back { gait crawl backward }
          command SpinLeft { gait rotate left 45 }
          command SpinRight { gait rotate right 45 }
      }
    fix: |
      robot mini {
          directions { F 0, L 90, B 180, R 270 }
          potential -10 .. 10
          stride 1 .. 4 start 2 2
          stride_diff { rightward .. -1, equal 0, leftward 1 .. }
          body { width 20, length 20, track 16, travel 0.5 }
          command Forward { gait crawl forward, left +1, right +1 }
          command Back { gait crawl backward }
          command SpinLeft { gait rotate left 45 }
          command SpinRight { gait rotate right 45 }
      }
  E0407:
    title: an entry in the wrong place
    text: |-
      `within` follows a `peak at`; `always` takes direction values and `each` rules; a module's
      transitions take `when` (events switch modes); a module's guards read its own sensors, not
      other modules' states.
    error: |
      module Avoid uses dist { within 45: 3, F 6, else 0 }
    fix: |
      module Avoid uses dist { F 6, else 0 }
  E0408:
    title: the mission's event carries no landmark ID
    text: |-
      The mission ends a leg when its `advance on` event is emitted with the target landmark's ID:
      emit it `with id(RECEIVERS)`.
    error: |
      sensor ir: landmark[1] { at 0  guards F }
      sensor heading: compass deg
      module Seek uses ir, heading {
          state Look initial { peak at bearing(heading): 5, else 0  -> Home when any ir == short }
          state Home { else -1  emit goal after 2 ticks  -> Look when no ir == short }
      }
      mode Run initial { on Avoid, Seek }
      mission { landmarks ir  compass heading  advance on goal }
    fix: |
      sensor ir: landmark[1] { at 0  guards F }
      sensor heading: compass deg
      module Seek uses ir, heading {
          state Look initial { peak at bearing(heading): 5, else 0  -> Home when any ir == short }
          state Home { else -1  emit goal with id(ir) after 2 ticks  -> Look when no ir == short }
      }
      mode Run initial { on Avoid, Seek }
      mission { landmarks ir  compass heading  advance on goal }
  E0501:
    title: a state that can never be reached
    text: No chain of transitions leads from the initial state (or mode) to this one.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
          state Spare { else 0  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near
              -> Spare when dist[0] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
          state Spare { else 0  -> Clear when dist[1] >= far }
      }
  E0502:
    title: a trap
    text: |-
      A state, or a set of states, has no way back to the initial (normal operating) one: once there,
      the robot stays. Add a transition out, or mark a state `final` if that is meant.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1   }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  E0503:
    title: a transition an `assert only` forbids
    text: |-
      `assert S only -> T1, T2` declares that state S goes only to the listed states; a transition of
      S to another breaks it.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
          assert Blocked only -> Blocked
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
          assert Blocked only -> Clear
      }
  E0504:
    title: a property fails
    text: |-
      The exhaustive check found a reachable situation (mode, module states, sensor levels) in which
      the selected direction breaks an `assert`. The notes give the situation and whether the
      compiled controller confirms it.
    error: |
      module Avoid uses dist { F 6, else 0 }
      assert never selects each dist <= near
    fix: |
      module Avoid uses dist { always { each dist <= near: -5 }  F 6, else 0 }
      assert never selects each dist <= near
  E0505:
    title: a complete state misses readings
    text: |-
      A state declared `complete` promises that on every reading one of its transitions fires; on
      the readings in the note none does.
    error: |
      module Avoid uses dist {
          state Clear initial complete { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial complete { F 6, else 0  -> Blocked when dist[1] <= near
              -> Clear when dist[1] >= mid }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  W0401:
    title: no body
    text: |-
      Without a `body` pfc takes the robot to be the paper's, 23 x 30 cm with every sensor at its
      centre, for the simulator and the body check.
    error: |
      robot mini {
          directions { F 0, L 90, B 180, R 270 }
          potential -10 .. 10
          stride 1 .. 4 start 2 2
          stride_diff { rightward .. -1, equal 0, leftward 1 .. }
          command Forward { gait crawl forward, left +1, right +1 }
          command Back { gait crawl backward }
          command SpinLeft { gait rotate left 45 }
          command SpinRight { gait rotate right 45 }
      }
    fix: |
      robot mini {
          directions { F 0, L 90, B 180, R 270 }
          potential -10 .. 10
          stride 1 .. 4 start 2 2
          stride_diff { rightward .. -1, equal 0, leftward 1 .. }
          body { width 20, length 20, track 16, travel 0.5 }
          command Forward { gait crawl forward, left +1, right +1 }
          command Back { gait crawl backward }
          command SpinLeft { gait rotate left 45 }
          command SpinRight { gait rotate right 45 }
      }
  W0402:
    title: an event nobody consumes
    text: A module emits an event that no mode transition and not the mission waits for.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  emit blocked  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near }
          state Blocked { B 3, else -1  emit blocked  -> Clear when dist[1] >= far }
      }
      mode Run initial { on Avoid  -> Run on blocked }
  W0403:
    title: a module no mode switches on
    text: 'No event mode lists the module in its `on`: it never runs.'
    error: |
      module Idle uses dist { else 0 }
    fix: |
      module Idle uses dist { else 0 }
      mode Run initial { on Avoid, Idle }
  W0501:
    title: two transitions can fire at once
    text: |-
      Two transitions of one state, with the same priority, can both hold on some reading; the first
      in source order wins, which is easy to get wrong. Give one a higher `priority`, or make the
      guards exclusive.
    error: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near
              -> Blocked when dist[0] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
    fix: |
      module Avoid uses dist {
          state Clear initial { F 6, else 0  -> Blocked when dist[1] <= near priority 1
              -> Blocked when dist[0] <= near }
          state Blocked { B 3, else -1  -> Clear when dist[1] >= far }
      }
  W0502:
    title: too many combinations to check exhaustively
    text: |-
      A module's states times the combinations of the sensor levels its guards tell apart exceed
      2,000,000, or all modules' reachable situations are too many to search: the exhaustive
      checks (overlapping guards, `complete` states, the properties) are skipped, and say so.
      Fewer elements or levels, or guards that tell fewer levels apart, bring it under.
    error: |
      sensor ring: distance[11] cm {
          at 0 30 60 90 120 150 180 210 240 270 300
          guards F F L L B B B R R R F
          levels { touch < 10, near < 20, mid < 40, far }
      }
      module Avoid uses ring {
          state Clear initial {
              F 6, else 0
              -> Blocked when count(ring == touch) >= 1 and count(ring == near) >= 2 and count(ring == mid) >= 3
          }
          state Blocked { B 3, else -1  -> Clear when all ring == far }
      }
    fix: |
      sensor ring: distance[6] cm {
          at 0 60 120 180 240 300
          guards F L B B R F
          levels { touch < 10, near < 20, mid < 40, far }
      }
      module Avoid uses ring {
          state Clear initial {
              F 6, else 0
              -> Blocked when count(ring == touch) >= 1 and count(ring == near) >= 2 and count(ring == mid) >= 3
          }
          state Blocked { B 3, else -1  -> Clear when all ring == far }
      }
  W0503:
    title: the body can hit what no sensor sees
    text: |-
      The body check sweeps the body's motion over one period for every direction a collision
      property forbids, and found a zone that no element forbidding that direction sees: the
      property is proved over sensor levels, but the sensors do not cover the body's path. The
      notes give each zone and a way to close it (an element that could guard the direction too,
      or where to mount one). An error with `--strict`.
    error: |
      assert never selects each dist <= near
    fix: |
      # no collision property until elements are mounted where the notes say
    note: The prelude's three beams, all at the body's centre, leave its corners blind.
  Y0101:
    title: not valid YAML
    text: |-
      The world, mission or hardware file cannot be read as YAML (or is nested beyond reason, or uses
      an alias `*name`, which pfc's files never need). The position is where the YAML reader gave up.
    error: |
      size: [400, 600
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0102:
    title: an empty YAML file
    text: The file holds no document at all.
    error: |
      # nothing yet
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0201:
    title: unknown key
    text: A key the file's format does not have; the hint names the closest one, or lists them.
    error: |
      sise: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0202:
    title: a key given twice
    text: YAML would keep the last; pfc says so instead.
    error: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
      size: [500, 600]
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0203:
    title: a missing key
    text: A key the format requires is not there.
    error: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0301:
    title: a value of the wrong type
    text: |-
      A value is not what the key takes: a mapping, a list, a number, a whole number, text, an
      `[x, y]` point.
    error: |
      size: 400
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0302:
    title: a value out of range
    text: A number that must be positive or finite is not, or a list is too short.
    error: |
      size: [0, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0401:
    title: an obstacle's shape is malformed
    text: |-
      An obstacle is exactly one of `box: [x_min, y_min, x_max, y_max]`, with each minimum below
      its maximum, or `polygon: [[x, y], ...]`.
    error: |
      size: [400, 600]
      obstacles:
        - {box: [200, 300, 150, 350]}
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    fix: |
      size: [400, 600]
      obstacles:
        - {box: [150, 300, 200, 350]}
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0402:
    title: a landmark ID used twice
    text: |-
      The robot tells landmarks apart only by the ID their beams carry, and a route names them by
      it: each landmark needs its own.
    error: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
        - {id: 1, at: [200, 540]}
      start: {at: [200, 60], heading: 0}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
        - {id: 2, at: [200, 540]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0403:
    title: a landmark's short beam as wide as its wide one
    text: |-
      A landmark sends a wide beam and, inside it, a narrow (short) one that says the robot is
      right under it (paper, sec. 2.3.1): `short_radius` must be smaller than `wide_radius`.
    error: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60], wide_radius: 40, short_radius: 60}
      start: {at: [200, 60], heading: 0}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60], wide_radius: 60, short_radius: 20}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0404:
    title: the robot or a landmark placed where it cannot be
    text: |-
      The start and every landmark lie inside the world, and the robot's footprint at the start
      (the spec's `body`) touches no wall or obstacle: a run that starts in a collision measures
      nothing.
    error: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 700], heading: 0}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
      start: {at: [200, 60], heading: 0}
    kind: world
  Y0405:
    title: a mission naming a landmark or leg that is not there
    text: |-
      A mission's `route` lists landmark IDs the world has, and its `bearings` are keyed by the
      route's legs (`"1-2"`: from landmark 1 to landmark 2).
    error: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
        - {id: 2, at: [200, 540]}
      start: {at: [200, 60], heading: 0}
      mission: {route: [1, 3], bearings: {"1-2": 0}}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
        - {id: 2, at: [200, 540]}
      start: {at: [200, 60], heading: 0}
      mission: {route: [1, 2], bearings: {"1-2": 0}}
    kind: world
  Y0406:
    title: a leg of the route without a bearing
    text: |-
      A warning: on a leg with no bearing the mission's compass points nowhere, so a module led
      by `bearing(heading)` has nothing to follow until a landmark is seen.
    error: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
        - {id: 2, at: [200, 540]}
      start: {at: [200, 60], heading: 0}
      mission: {route: [1, 2]}
    fix: |
      size: [400, 600]
      landmarks:
        - {id: 1, at: [200, 60]}
        - {id: 2, at: [200, 540]}
      start: {at: [200, 60], heading: 0}
      mission: {route: [1, 2], bearings: {"1-2": 0}}
    kind: world
  Y0501:
    title: a baud rate no serial port runs at
    text: A port's `baud` is one of the standard rates (9600, 19200, 38400, 57600, 115200, ...).
    error: |
      sensors: {port: /dev/ttyUSB0, baud: 38000, frame: [dist]}
      motors: {port: /dev/ttyUSB1, baud: 38400}
      calibration:
        dist: {a: 2034, b: 50, c: 4.5}
    fix: |
      sensors: {port: /dev/ttyUSB0, baud: 38400, frame: [dist]}
      motors: {port: /dev/ttyUSB1, baud: 38400}
      calibration:
        dist: {a: 2034, b: 50, c: 4.5}
    kind: hardware
  Y0502:
    title: a sensor frame that does not match the spec's sensors
    text: |-
      `sensors.frame` lists the fields of the sensor board's S frame in order: every sensor of
      the spec once, and nothing else (docs/protocol.md).
    error: |
      sensors: {port: /dev/ttyUSB0, baud: 38400, frame: [dist, dist]}
      motors: {port: /dev/ttyUSB1, baud: 38400}
      calibration:
        dist: {a: 2034, b: 50, c: 4.5}
    fix: |
      sensors: {port: /dev/ttyUSB0, baud: 38400, frame: [dist]}
      motors: {port: /dev/ttyUSB1, baud: 38400}
      calibration:
        dist: {a: 2034, b: 50, c: 4.5}
    kind: hardware
  Y0503:
    title: a calibration missing, or of the wrong kind for its sensor
    text: |-
      Every distance sensor and compass needs a calibration (a distance's `inverse`, `linear` or
      `table`; a compass's `scale` and `offset`); landmark receivers send IDs and need none
      (docs/hardware.md).
    error: |
      sensors: {port: /dev/ttyUSB0, baud: 38400, frame: [dist]}
      motors: {port: /dev/ttyUSB1, baud: 38400}
    fix: |
      sensors: {port: /dev/ttyUSB0, baud: 38400, frame: [dist]}
      motors: {port: /dev/ttyUSB1, baud: 38400}
      calibration:
        dist: {a: 2034, b: 50, c: 4.5}
    kind: hardware
  Y0504:
    title: a period, watchdog or calibration the robot would refuse
    text: |-
      The run loop refuses to start on a profile that would be unsafe: a period or watchdog out
      of its limits, a watchdog shorter than the period, a calibration that would read a
      sensor-fault count or noise as a distance (docs/reliability.md, docs/hardware.md).
      `pfc hardware` says the same before the profile reaches the robot.
    error: |
      period_ms: 100
      watchdog_ms: 50
      sensors: {port: /dev/ttyUSB0, baud: 38400, frame: [dist]}
      motors: {port: /dev/ttyUSB1, baud: 38400}
      calibration:
        dist: {a: 2034, b: 50, c: 4.5}
    fix: |
      period_ms: 100
      watchdog_ms: 300
      sensors: {port: /dev/ttyUSB0, baud: 38400, frame: [dist]}
      motors: {port: /dev/ttyUSB1, baud: 38400}
      calibration:
        dist: {a: 2034, b: 50, c: 4.5}
    kind: hardware
  Y0701:
    title: a step naming a reading set the file does not define
    text: |-
      Each step of a scenario starts from a reading set named under the file's `readings:`
      (docs/scenarios.md); `pfc test` checks every name before anything runs.
    error: |
      readings:
        clear: {dist: [50, 50, 50]}
      scenarios:
        - name: clear ahead
          steps:
            - reading: claer
              expect: {behavior: Forward}
    fix: |
      readings:
        clear: {dist: [50, 50, 50]}
      scenarios:
        - name: clear ahead
          steps:
            - reading: clear
              expect: {behavior: Forward}
    kind: scenario
  Y0702:
    title: a reading of a sensor the spec has not, or a reading set without one it has
    text: |-
      A reading set gives every sensor of the spec, by the spec's names, and nothing else: the
      compiled controller refuses a reading with a sensor missing. A step's override (`dist:
      [...]`, `dist[2]: 12`) names one of the spec's sensors too.
    error: |
      readings:
        clear: {dist: [50, 50, 50], heading: 0}
      scenarios:
        - name: clear ahead
          steps: [clear]
    fix: |
      readings:
        clear: {dist: [50, 50, 50]}
      scenarios:
        - name: clear ahead
          steps: [clear]
    kind: scenario
  Y0703:
    title: a reading its sensor cannot give
    text: |-
      Readings are shaped as the spec's sensors: a distance sensor of N elements takes N
      distances in cm (0 or more) or level names of that sensor; a compass a number of degrees;
      landmark receivers one entry each, `null` or `{beam: wide|short, id: N}`. An element
      override (`dist[2]: near`) names an element the sensor has.
    error: |
      readings:
        blocked: {dist: [50, near]}
      scenarios:
        - name: blocked ahead
          steps: [blocked]
    fix: |
      readings:
        blocked: {dist: [50, near, 50]}
      scenarios:
        - name: blocked ahead
          steps: [blocked]
    kind: scenario
  Y0704:
    title: a scenario naming a direction, command, mode, module, state, event or arbiter the spec has not
    text: |-
      An expectation's direction, command (`behavior`), mode, module (`states`, `decider`), state
      and event names are the spec's (its commands include `Stop`, its events the mission's `leg`
      and `complete`); a misspelt one could never match, so it is an error before anything runs.
      So is `arbiter: subsumption` for a spec with no `subsumption` list, and a `mission` for a
      spec that declares none (its controller would ignore it).
    error: |
      readings:
        blocked: {dist: [50, 10, 50]}
      scenarios:
        - name: blocked ahead
          steps:
            - reading: blocked
              expect: {states: {Avoid: Blokced}}
    fix: |
      readings:
        blocked: {dist: [50, 10, 50]}
      scenarios:
        - name: blocked ahead
          steps:
            - reading: blocked
              expect: {states: {Avoid: Blocked}}
    kind: scenario
  Y0705:
    title: two scenarios with one name
    text: |-
      `pfc test` reports each scenario by its name and `-k` selects by it, so each scenario of a
      file has its own.
    error: |
      readings:
        clear: {dist: [50, 50, 50]}
      scenarios:
        - name: clear ahead
          steps: [clear]
        - name: clear ahead
          steps: [clear, clear]
    fix: |
      readings:
        clear: {dist: [50, 50, 50]}
      scenarios:
        - name: clear ahead
          steps: [clear]
        - name: clear ahead, twice
          steps: [clear, clear]
    kind: scenario
  T0101:
    title: a trace or log line that is not JSON
    text: |-
      `pfc replay` reads a `pfc sim --trace` file or a robot's `--log`: one JSON object a line, the
      first the header. A line cut short (a run killed mid-write, a full disk) or edited by hand
      is reported with its line and column before anything is drawn.
    error: |
      {"pfc_log": 1, "robot": "mini", "period_s": 0.1, "ports": {"sensors": "/dev/ttyUSB0"}, "sensors": []
    fix: |
      {"pfc_log": 1, "robot": "mini", "period_s": 0.1, "ports": {"sensors": "/dev/ttyUSB0"}, "sensors": []}
    kind: trace
  T0301:
    title: a trace or log line with a field missing or wrong
    text: |-
      Every field `pfc replay` shows is checked first: its presence, its type and its range
      (docs/protocol.md, "The robot's log"), so a damaged line is an error at its place, never a
      crash of the view.
    error: |
      {"pfc_log": 1, "robot": "mini", "period_s": 0, "ports": {"sensors": "/dev/ttyUSB0"}, "sensors": []}
    fix: |
      {"pfc_log": 1, "robot": "mini", "period_s": 0.1, "ports": {"sensors": "/dev/ttyUSB0"}, "sensors": []}
    kind: trace
