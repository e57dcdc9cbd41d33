"""An independent reference controller for every spec: the spec MODEL (pfc/model.py, as
`pfc.lang.loader.load(path).spec` gives it) interpreted directly, one tick at a time.

It is written from docs/language.md (the "docs" below, cited by section) and the paper's
method as /work/shared/DESIGN.md sec. 2 restates it, and shares no code with pfc/codegen/ or
pfc/runtime/: nothing is precomputed into tables, levels are found by walking the thresholds,
the nearest direction by measuring every angle. It is slow on purpose and plain; the
differential tests (tests/test_reference.py) hold the compiled package to it.

    ref = Reference(spec, mission={"route": [1, 2], "bearings": {"1-2": 0}}, arbiter=None)
    ref.strides = [3, 5]                # settable, like the compiled Controller's
    d = ref.step(readings)              # a dict: behavior, direction, mode, module_states,
                                        # potentials, vectors, strides, events, decider

Where the docs leave a case open the choice made is marked "(open)" below; the test module's
docstring lists them.
"""

from __future__ import annotations

from pfc import model as m

LANDMARK = ("none", "wide", "short")       # docs, Sensors: `none`, `wide`, `short`, in that order
IMPLICIT_MODE = "Run"                      # (open) a spec with no `mode`: every module is on


def oplus(x: int, y: int) -> int:
    """Eq. 1 (docs, "Combination and selection"): for x <= y, x + y when x*y >= 0, else x."""
    x, y = min(x, y), max(x, y)
    return x + y if x * y >= 0 else x


def apart(a: int, b: int) -> int:
    """The angle between two bearings in degrees, 0 .. 180."""
    d = abs(a - b) % 360
    return min(d, 360 - d)


def compare(a: int, op: str, b: int) -> bool:
    return {"==": a == b, "!=": a != b, "<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}[op]


def by_priority(spec, transitions):
    """Docs, Modules step 1 and "Event modes": the highest `priority` first (none counts as
    0), then source order."""
    prio = [spec.value(t.priority) if t.priority is not None else 0 for t in transitions]
    order = []
    for p in sorted(set(prio), reverse=True):
        order += [j for j, q in enumerate(prio) if q == p]
    return order


class Reference:
    def __init__(self, spec: m.Spec, mission: dict | None = None, arbiter: str | None = None):
        self.spec, v, r = spec, spec.value, spec.robot
        self.dirs = [d.name for d in r.directions]
        self.angle = {d.name: v(d.angle) % 360 for d in r.directions}
        # docs, "Combination and selection": ties go to the direction nearest the front,
        # then the first in `directions` order
        self.front = sorted(self.dirs, key=lambda d: (apart(self.angle[d], 0), self.dirs.index(d)))
        self.lo, self.hi = (v(x) for x in r.potential)
        self.stride_lo, self.stride_hi = (v(x) for x in r.stride)
        self.strides = [v(x) for x in r.stride_start]
        self.arbiter = arbiter or (spec.arbiter.kind if spec.arbiter else "potential")
        self.modes = {md.name: md for md in spec.modes}
        self.mode = next((md.name for md in spec.modes if md.initial), IMPLICIT_MODE)
        # per module: its state, ticks held in it, and each transition's `for N ticks` count
        self.state = {mod.name: next(s.name for s in mod.states if s.initial) for mod in spec.modules}
        self.held = {mod.name: 0 for mod in spec.modules}
        self.count = {mod.name: {} for mod in spec.modules}
        self.mode_count = {}
        self.pending: set = set()                 # event names emitted in the previous tick
        mission = mission or {}
        self.route = list(mission.get("route", []))
        self.bearings = {str(k): round(b) % 360 for k, b in (mission.get("bearings") or {}).items()}
        self.leg, self.complete = 0, False

    # ------------------------------------------------------------ the mission (docs, "Event modes and the mission")
    def target(self):
        """The landmark ID the current leg heads for; None without a route or once complete."""
        if self.spec.mission is None or not self.route or self.complete:
            return None
        return self.route[self.leg + 1] if len(self.route) > 1 else self.route[0]

    def leg_bearing(self):
        if self.spec.mission is None or len(self.route) < 2 or self.complete:
            return None
        return self.bearings.get(f"{self.route[self.leg]}-{self.route[self.leg + 1]}")

    # ------------------------------------------------------------ readings (docs, "Sensors and groups")
    def read(self, readings):
        """{sensor: per element level index} (distance: the first j with reading < T_j, the
        last level beyond; receivers: none 0, wide 1, short 2), the receivers' IDs, and the
        compass headings in whole degrees."""
        levels, ids, headings = {}, {}, {}
        target = self.target()
        for s in self.spec.sensors:
            r = readings[s.name]
            if s.kind == "distance":
                bounds = [self.spec.value(lv.below) for lv in s.levels if lv.below is not None]
                levels[s.name] = [next((j for j, t in enumerate(bounds) if x < t), len(bounds)) for x in r]
            elif s.kind == "landmark":
                seen = [self.receiver(x, target) for x in r]
                levels[s.name] = [lv for lv, _ in seen]
                ids[s.name] = [i for _, i in seen]
            else:
                headings[s.name] = round(r) % 360
        return levels, ids, headings

    @staticmethod
    def receiver(x, target):
        """(level, ID) of one receiver. Only the current leg's landmark counts (docs, mission);
        of several frames, the leg's; (open) with no leg, the strongest beam, first of equals."""
        frames = [] if x is None else x if isinstance(x, list) else [x]
        frames = [f for f in frames if target is None or f["id"] == target]
        if not frames:
            return 0, None
        best = max(frames, key=lambda f: f["beam"] == "short")     # max keeps the first of equals
        return LANDMARK.index(best["beam"]), best["id"]

    def strongest(self, name, levels):
        """Docs, Modules: the receiver with the strongest beam (short over wide), ties to the
        one mounted nearest the front, then the first declared; None when none sees one."""
        s = self.spec.sensor(name)
        lv = levels[name]
        mounts = [self.spec.value(a) for a in s.mounts] or [0] * len(lv)
        seen = [i for i in range(len(lv)) if lv[i] > 0]
        return min(seen, key=lambda i: (-lv[i], apart(mounts[i], 0), i)) if seen else None

    def nearest(self, bearing):
        """The direction nearest a relative bearing; (open) ties in front order."""
        return min(self.front, key=lambda d: apart(self.angle[d], bearing))

    def bearing(self, name, levels, headings):
        """Docs, Modules: `bearing(compass)` is the mission leg's bearing relative to the
        heading (compass clockwise, directions counter-clockwise); `bearing(receivers)` the
        direction the strongest receiver guards ((open) its first, if it guards several)."""
        s = self.spec.sensor(name)
        if s.kind == "landmark":
            i = self.strongest(name, levels)
            return None if i is None else s.guards[i][0]
        leg = self.leg_bearing()
        if self.spec.mission is None or self.spec.mission.compass != name or leg is None:
            return None
        return self.nearest((headings[name] - leg) % 360)

    # ------------------------------------------------------------ guards
    def level_of(self, sel, level):
        s = self.spec.resolve(sel)
        return LANDMARK.index(level) if s.kind == "landmark" else [x.name for x in s.levels].index(level)

    def tests(self, sel, op, level, levels):
        """Per element of the selection: does it compare true with the named level?"""
        s, n = self.spec.resolve(sel), self.level_of(sel, level)
        return [compare(levels[s.name][e], op, n) for e in self.spec.elements(sel)]

    def holds(self, g, levels, headings, states) -> bool:
        if g is None:
            return True
        if isinstance(g, m.Truth):
            return g.value
        if isinstance(g, m.Not):
            return not self.holds(g.operand, levels, headings, states)
        if isinstance(g, m.And):
            return all(self.holds(x, levels, headings, states) for x in g.operands)
        if isinstance(g, m.Or):
            return any(self.holds(x, levels, headings, states) for x in g.operands)
        if isinstance(g, m.Compare):          # one element (a check rejects a longer selection)
            return self.tests(g.select, g.op, g.level, levels)[0]
        if isinstance(g, m.Quantified):
            t = self.tests(g.select, g.op, g.level, levels)
            return {"any": any(t), "all": all(t), "no": not any(t)}[g.quantifier]
        if isinstance(g, m.Counted):
            return compare(sum(self.tests(g.select, g.op, g.level, levels)), g.count_op, self.spec.value(g.count))
        if isinstance(g, m.InState):
            return states[g.module] == g.state
        if isinstance(g, m.BearingIs):        # with no bearing `==` is false and `!=` true
            b = self.bearing(g.sensor, levels, headings)
            return (b == g.direction) == (g.op == "==")
        raise TypeError(g)

    # ------------------------------------------------------------ a state's vector (docs, Modules step 2)
    def vector(self, mod, state, levels, headings, states):
        v, dirs = self.spec.value, self.dirs
        out = {d: 0 for d in dirs}
        for e in state.entries:
            if isinstance(e, m.Default):
                out = {d: v(e.value) for d in dirs}
        explicit = {e.direction: v(e.value) for e in state.entries if isinstance(e, m.DirValue) and e.guard is None}
        peak = next((e for e in state.entries if isinstance(e, m.Peak)), None)
        p = self.bearing(peak.sensor, levels, headings) if peak else None
        if p is not None:
            out[p] = v(peak.value)
            spread = {}
            for w in (e for e in state.entries if isinstance(e, m.Within)):    # the first it falls in
                for d in dirs:
                    if d != p and d not in spread and apart(self.angle[d], self.angle[p]) <= v(w.degrees):
                        spread[d] = v(w.value)
            out.update(spread)
        out.update(explicit)                  # explicit entries override the peak and spreads
        rules = [(e, False) for e in state.entries] + [(e, True) for e in mod.always]
        for e, always in rules:               # then each rules and conditional entries, by eq. 1
            if isinstance(e, m.Each):
                guards = self.spec.guards_of(e.select)
                hit = [el for el, ok in zip(self.spec.elements(e.select),
                                            self.tests(e.select, e.op, e.level, levels)) if ok]
                for d in dirs:                # once per direction, however many elements guard it
                    if any(d in guards[el] for el in hit):
                        out[d] = oplus(out[d], v(e.value))
            elif isinstance(e, m.DirValue) and (e.guard is not None or always):
                if self.holds(e.guard, levels, headings, states):
                    out[e.direction] = oplus(out[e.direction], v(e.value))
        return {d: max(self.lo, min(self.hi, x)) for d, x in out.items()}

    # ------------------------------------------------------------ one tick
    def step(self, readings) -> dict:
        spec, v = self.spec, self.spec.value
        levels, ids, headings = self.read(readings)

        # docs, "Event modes": chain the mode's transitions on last tick's events (each used
        # once) and this tick's readings until none fires or a mode is entered a second time
        # (the tick's first mode counts as entered; (open) the chain stops in that mode)
        unused, visited = set(self.pending), {self.mode}
        while self.mode in self.modes:
            md = self.modes[self.mode]
            fired = None
            for j in by_priority(spec, md.transitions):
                t = md.transitions[j]
                ok = (t.event is None or t.event in unused) and self.holds(t.guard, levels, headings, self.state)
                if t.ticks is not None:
                    self.mode_count[j] = self.mode_count.get(j, 0) + 1 if ok else 0
                    ok = self.mode_count[j] >= v(t.ticks)
                if ok:
                    fired = t
                    break
            if fired is None:
                break
            unused.discard(fired.event)
            self.mode, self.mode_count = fired.target, {}
            if self.mode in visited:
                break
            visited.add(self.mode)
        on = self.modes[self.mode].modules if self.mode in self.modes else [x.name for x in spec.modules]

        # docs, Modules: the modules switched on step in declaration order
        vectors, events = {}, []
        for mod in spec.modules:
            if mod.name not in on:
                continue
            name = mod.name
            state = mod.state(self.state[name])
            fired = None
            for j in by_priority(spec, state.transitions):
                t = state.transitions[j]
                ok = self.holds(t.guard, levels, headings, self.state)
                if t.ticks is not None:       # consecutive ticks in this state, this one included
                    self.count[name][j] = self.count[name].get(j, 0) + 1 if ok else 0
                    ok = self.count[name][j] >= v(t.ticks)
                if ok:
                    fired = t
                    break
            if fired is not None:             # entered (or re-entered): counting starts again
                self.state[name], self.held[name], self.count[name] = fired.target, 0, {}
                state = mod.state(fired.target)
            self.held[name] += 1              # the entering tick counts as 1
            vectors[name] = self.vector(mod, state, levels, headings, self.state)
            for e in state.emits:             # docs, Modules step 3
                if e.after is None or self.held[name] >= v(e.after):
                    i = self.strongest(e.payload, levels) if e.payload else None
                    events.append({"event": e.event, "source": name,
                                   "id": None if i is None else ids[e.payload][i]})

        # docs, "Combination and selection"
        decider, potentials = None, None
        if self.arbiter == "potential":
            potentials = {d: 0 for d in self.dirs}        # 0 is the identity of eq. 1
            for vec in vectors.values():
                potentials = {d: oplus(potentials[d], vec[d]) for d in self.dirs}
        else:
            for layer in spec.subsumption.layers:
                if layer.module in vectors and self.holds(layer.guard, levels, headings, self.state):
                    decider, potentials = layer.module, vectors[layer.module]
                    break
        direction = None
        if potentials is not None and not self.complete and max(potentials.values()) >= 0:
            top = max(potentials.values())
            direction = next(d for d in self.front if potentials[d] == top)

        # docs, "The decision table": Table 1 with the strides as they are, then the effects
        strides = tuple(self.strides)
        behavior = "Stop" if direction is None else self.command(direction, strides[0] - strides[1])
        self.effects(behavior)

        # the mission: the first advance event with the target's ID ends the leg
        target = self.target()
        if target is not None:
            for e in list(events):
                if e["event"] == spec.mission.advance_on and e["id"] == target:
                    last = self.leg + 2 >= len(self.route)
                    self.complete, self.leg = last, self.leg + (0 if last else 1)
                    events.append({"event": "complete" if last else "leg", "source": "mission", "id": target})
                    break
        self.pending = {e["event"] for e in events}
        return {"behavior": behavior, "direction": direction, "mode": self.mode,
                "module_states": dict(self.state), "potentials": potentials, "vectors": vectors,
                "strides": strides, "events": events, "decider": decider}

    def command(self, direction, diff):
        """Row r of the direction, shifted by the class of `left - right`, clamped to the table;
        directions in `fixed` ignore the difference."""
        table, v = self.spec.table, self.spec.value
        for f in table.fixed:
            if f.direction == direction:
                return f.command
        cls = next(c.name for c in self.spec.robot.stride_classes
                   if (c.interval.lo is None or v(c.interval.lo) <= diff)
                   and (c.interval.hi is None or diff <= v(c.interval.hi)))
        shift = next((v(s.rows) for s in table.shifts if s.stride_class == cls), 0)
        r = next(i for i, row in enumerate(table.rows) if row.direction == direction)
        return table.rows[max(0, min(len(table.rows) - 1, r + shift))].command

    def effects(self, behavior):
        """Docs, "The robot frame": effects apply in order, each clamped to the stride levels;
        `shorter`/`longer` change nothing while the strides are equal; `Stop` changes nothing."""
        cmd = next((c for c in self.spec.robot.commands if c.name == behavior), None)
        for e in (cmd.effects if cmd else ()):
            left, right = self.strides
            side = {"left": 0, "right": 1}.get(e.side)
            if side is None:
                if left == right:
                    continue
                side = int((left < right) != (e.side == "shorter"))
            x = self.strides[side] + self.spec.value(e.amount) if e.op == "+" else self.spec.value(e.amount)
            self.strides[side] = max(self.stride_lo, min(self.stride_hi, x))
