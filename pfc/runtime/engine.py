"""The control tick of the PF method, interpreted from a compiled spec's tables.

This is the tick as docs/language.md defines it, written once for every spec: pfc's
exhaustive checks confirm counterexamples with it, and the differential tests hold each
package's own controller (`step.py`, straight-line code specialised for its spec) to it,
decision for decision. One tick (docs/language.md, "Semantics"):

1. readings → level indices (landmark receivers keep only the current leg's landmark);
2. the event mode takes its first transition whose event came last tick or whose guard holds,
   and goes on from the new mode with the events not yet consumed;
3. every module the mode switches on takes a transition, outputs its vector, emits events;
4. the arbiter picks a direction: ⊕ of the vectors (potential) or the first active
   module's own vector (subsumption); all negative → Stop;
5. Table 1 maps the direction and the stride class to a command; the strides follow it;
6. a goal event at the leg's landmark ends the leg (`leg`), or the mission (`complete`).

Bad readings raise ValueError before any state changes: the run loop then stops the robot.
"""

from __future__ import annotations

from .pf import combine_all, select, strides_after
from .tick import (NOTHING, ControllerState, classify, compass_degrees, decision, held_for, no_reading,
                   receivers)


class Engine(ControllerState):
    """The spec's tables, interpreted: slow and plain, the reference for `step.py`."""

    def __init__(self, mission=None, arbiter: str | None = None):
        super().__init__(mission, arbiter)
        t = self.t
        self.vectors = t.VECTORS
        self.transitions = t.TRANSITIONS
        self.emits = t.EMITS

    # ------------------------------------------------------------ readings
    def _levels(self, readings):
        t = self.t
        if not isinstance(readings, dict):
            raise ValueError("readings must be a mapping of sensor name to reading")
        target = self.target if t.MISSION is not None else None
        lv, ctx = [], [None]
        for k, (name, kind, count, thresholds, order) in enumerate(t.SENSORS):
            if name not in readings:
                raise no_reading(name)
            r = readings[name]
            if kind == "distance":
                lv.append(classify(name, r, count, thresholds))
                ctx.append(None)
            elif kind == "landmark":
                levels, ids = receivers(name, r, count, target)
                lv.append(levels)
                best = t.strongest(k, levels) if any(levels) else None
                ctx.append(None if best is None else (t.GUARDED[k][best][0], ids[best]))
            else:
                lv.append((compass_degrees(name, r), -1))     # (heading, direction of the leg: none yet)
                ctx.append(None)
        if t.MISSION is not None:
            bearing = self.leg_bearing()
            if bearing is not None:
                k = t.MISSION[1]
                heading = lv[k][0]
                # compass bearings turn clockwise, the robot's directions counter-clockwise
                ctx[0] = t.NEAREST[(heading - bearing) % 360]
                lv[k] = (heading, ctx[0])
        return tuple(lv), ctx

    # ------------------------------------------------------------ one tick
    def step(self, readings):
        t = self.t
        lv, ctx = self._levels(readings)
        self.tick += 1
        states = self.states

        # 2. event modes: transitions chain while one fires, each event consumed once
        # (goal then leg in one tick passes through Arrival), never entering a mode twice
        pending, visited = self.pending, None
        while True:
            for j, (target, event, guard, ticks) in enumerate(t.MODE_TRANSITIONS[self.mode]):
                ok = (event is None or event in pending) and (guard is None or guard(lv, states))
                if ticks:
                    ok = held_for(self.mode_counters, j, ok, ticks)
                if ok:
                    if visited is None:         # sets only once a transition fires: rare
                        visited = {self.mode}
                    pending = pending - {event}
                    self.mode = target
                    self.mode_counters = [0] * len(t.MODE_TRANSITIONS[target])
                    break
            else:
                break
            if self.mode in visited:
                break
            visited.add(self.mode)
        on = t.MODES_ON[self.mode]

        # 3. modules
        events, vectors = [], []
        for k in on:
            s = states[k]
            counters = self.counters[k]
            for j, (target, guard, ticks) in enumerate(self.transitions[k][s]):
                ok = guard(lv, states)
                if ticks:
                    ok = held_for(counters, j, ok, ticks)
                if ok:
                    s = states[k] = target
                    self.held[k] = 0
                    self.counters[k] = [0] * len(self.transitions[k][target])
                    break
            self.held[k] += 1
            vectors.append((k, self.vectors[k][s](lv, ctx)))
            for event, payload, after in self.emits[k][s]:
                if self.held[k] >= after:
                    lm = ctx[payload + 1] if payload is not None else None
                    events.append({"event": event, "source": t.MODULES[k],
                                   "id": lm[1] if lm is not None else None})

        # 4. arbitration
        decider = None
        if self.arbiter == "potential":
            potentials = combine_all([v for _, v in vectors], len(t.DIRECTIONS))
            best = select(potentials, t.FRONT_ORDER)
        else:
            potentials, best = (-1,) * len(t.DIRECTIONS), None
            mine = dict(vectors)
            for k, guard in t.LAYERS:
                if k in mine and (guard is None or guard(lv, states)):
                    decider = t.MODULES[k]
                    potentials = mine[k]
                    best = select(potentials, t.FRONT_ORDER)
                    break
        if self.complete:
            best = None

        # 5. Table 1 and the strides
        strides = tuple(self.strides)
        if best is None:
            command = t.STOP
        else:
            command = t.DECIDE[best][t.CLASS_OF_DIFF[strides[0] - strides[1] + t.STRIDE_HI - t.STRIDE_LO]]
        if t.EFFECTS[command]:
            self.strides = strides_after(self.strides, t.EFFECTS[command], t.STRIDE_LO, t.STRIDE_HI)

        # 6. the mission
        if events and t.MISSION is not None and not self.complete:
            self.advance(events, t.MISSION[2])
        self.pending = frozenset(e["event"] for e in events) if events else NOTHING

        return decision((t, t.COMMANDS[command], None if best is None else t.DIRECTIONS[best],
                         t.MODES[self.mode], potentials, tuple(states), tuple(v for _, v in vectors), strides,
                         events, self.tick, self.arbiter, decider, tuple(k for k, _ in vectors)))
