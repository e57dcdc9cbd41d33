"""Exhaustive checks over the finite sensor-level domain, with the compiled controller's own code.

Sensor readings reach the controller only as levels (4 per distance sensor in the paper,
none/wide/short per receiver) and, for a compass, as the direction the leg's bearing
falls in, so every situation a module can meet is in a finite product. The checks run the
compiled guard and vector functions (`pfc.codegen.load_tables`) and the runtime's ⊕ and
selection, so they judge what the robot runs.

0. **One level per class.** Generated code reads a distance level only by comparing it with
   a constant (`lower._Lower.test` records each comparison), so levels of an element that
   agree on every comparison made of it behave alike everywhere: one of them stands for all
   (`level_choices`). Landmark levels are all tried, since they also pick the receiver that
   names the landmark.
1. **Per module, per state**, every reading of the module's own sensors is tried:
   transitions of equal priority whose guards hold together are reported with a witness
   reading, and a state declared `complete` must leave on every reading.
2. **Reachability.** An abstract run explores (mode, module states, mission done?,
   events pending) from the initial configuration. It over-approximates: any guard that
   some reading can make true or false may go either way, `for N ticks` and `after N ticks`
   may or may not have elapsed, and a goal event may end a leg, end the mission, or not
   match. Every configuration the robot can really be in is therefore visited. When the
   modules' states combine into too many configurations, each module is taken apart instead:
   it may be in any state its own transitions reach, beside any state of the others. That
   over-approximates further, so what it proves still holds.
3. **Properties** are decided in each reachable configuration at decision time, for every
   combination of the modules' outcomes (their new state and vector for each reading).
   Modules read disjoint sensors in the paper's spec, so each module's outcomes are
   enumerated alone and combined as a product. Two reductions keep this small, both sound:
   - outcomes that give a module the same (state, vector, property-relevant levels) are
     one outcome: nothing else about the reading can change the decision or the verdict;
   - for a direction to be selected its F must be >= 0, and by eq. 1 a single negative
     vetoes it, so a candidate direction is only combined across outcomes in which every
     module switched on gives it a value >= 0. The paper's `each dist <= near: -5` rule
     makes Avoid veto every near direction itself, which proves the collision property
     without combining anything.
   A failed property prints a counterexample: the mode, each module's state, the levels,
   every vector, F and the selected direction. It is replayed on a fresh compiled controller
   and marked confirmed or not (the over-approximations may reach situations that cannot arise).

Each search stops after MAX_STEPS with a warning saying what was not verified.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from .. import model as m
from ..codegen import load_tables
from ..codegen.lower import lower, priority_order
from ..diagnostics import ERROR, WARNING, Diagnostic
from ..lang.printer import declaration
from ..runtime.pf import combine_all, select


@dataclass
class Stats:
    readings: int = 0          # (state, reading) pairs tried per module
    represented: int = 0       # (state, reading) pairs those stand for (see `level_choices`)
    configurations: int = 0    # abstract configurations reached
    combinations: int = 0      # module-outcome combinations examined for properties
    per_module: bool = False   # reachability taken module by module (too many configurations)
    counterexamples: list = None   # one dict per failed property, replayable (see `replay`)

    def __post_init__(self):
        self.counterexamples = []


MAX_STEPS = 300_000         # abstract successor expansions and guard evaluations, or property combinations, at most
JOINT_STATES = 20_000       # more combinations of module states than this: search module by module


class _TooBig(Exception):
    """The exhaustive search would take too long; what was not decided is said in a warning."""


class _Verifier:
    def __init__(self, spec: m.Spec):
        self.spec = spec
        self.low = lower(spec)
        self.t = load_tables(self.low)
        self.stats = Stats()
        self.out: list[Diagnostic] = []
        names = [s["name"] for s in self.low.sensors]
        self.uses = [frozenset(names.index(u) for u in mod.uses) for mod in spec.modules]
        self.truth_cache: dict = {}
        self.overlaps: dict = {}
        self.incomplete: dict = {}
        self.choices = self.level_choices()

    def level_choices(self) -> dict[int, list[tuple[int, ...]]]:
        """Per distance sensor, per element: the levels worth trying, one from each class of
        levels that no comparison tells apart.

        Guards, vectors and properties read a distance level only by comparing it with a
        constant (`lower._Lower.test`), so two levels that agree on every comparison made of
        that element give the same guards, vectors and verdicts. Landmark levels also decide
        which receiver names the landmark, so all of theirs are tried.
        """
        tests = {key: set(ops) for key, ops in self.low.level_tests.items()}
        for prop in self.spec.properties:
            if isinstance(prop, m.NeverSelects) and prop.each is not None:
                k, elements, n, op = self.each_test(prop)
                for e in elements:
                    tests.setdefault((k, e), set()).add((op, n))
        choices = {}
        for k, s in enumerate(self.low.sensors):
            if s["kind"] != "distance":
                continue
            per = []
            for e in range(s["count"]):
                first = {}
                for level in range(len(s["levels"])):
                    agrees = tuple(_CMP[op](level, n) for op, n in sorted(tests.get((k, e), ())))
                    first.setdefault(agrees, level)
                per.append(tuple(sorted(first.values())))
            choices[k] = per
        return choices

    def domain_size(self, k: int, reduced: bool = True) -> int:
        """(state, reading) pairs of module k: those `module_outcomes` tries, or (not reduced)
        all those they stand for."""
        size = len(self.spec.modules[k].states)
        for j in self.uses[k]:
            s = self.low.sensors[j]
            if s["kind"] == "compass":
                size *= len(self.low.directions) + 1
            elif reduced and j in self.choices:
                for levels in self.choices[j]:
                    size *= len(levels)
            else:
                size *= len(s["levels"]) ** s["count"]
        return size

    def each_test(self, prop: m.NeverSelects):
        """(sensor index, elements, level index, operator) of `never selects each ...`."""
        sensor = self.spec.resolve(prop.each.select)
        k = [s["name"] for s in self.low.sensors].index(sensor.name)
        names = [x.name for x in sensor.levels] if sensor.kind == "distance" else list(m.LANDMARK_LEVELS)
        return k, self.spec.elements(prop.each.select), names.index(prop.each.level), prop.each.op

    # ------------------------------------------------------------ the reading domain
    def domain(self, sensors):
        """Every combination of levels of these sensors, as (lv, ctx, {sensor: levels})."""
        parts = []
        for k in sorted(sensors):
            s = self.low.sensors[k]
            if s["kind"] == "compass":
                parts.append([(k, p) for p in [None] + list(range(len(self.low.directions)))])
            else:
                levels = self.choices.get(k) or [range(len(s["levels"]))] * s["count"]
                parts.append([(k, lv) for lv in itertools.product(*levels)])
        for combo in itertools.product(*parts):
            yield self.assemble(dict(combo))

    def assemble(self, chosen: dict):
        """lv and ctx as the engine builds them; sensors not chosen read their first level."""
        t, lv, ctx = self.t, [], [None]
        for k, s in enumerate(self.low.sensors):
            value = chosen.get(k)
            if s["kind"] == "compass":
                lv.append((0,))
                ctx.append(None)
                ctx[0] = value
                continue
            levels = value if value is not None else (0,) * s["count"]
            lv.append(levels)
            best = None
            if s["kind"] == "landmark":
                for i in s["order"]:            # strongest beam, nearest the front: as the engine
                    if levels[i] and (best is None or levels[i] > levels[best]):
                        best = i
            ctx.append(None if best is None else (t.GUARDED[k][best], 1))
        return tuple(lv), ctx, chosen

    # ------------------------------------------------------------ 1. per module, per state
    def module_outcomes(self, k: int, keys):
        """Per state p of module k: {(post state, vector, property keys): witness} over every reading.

        One pass over the readings serves every state: the readings and vectors are the costly part.
        """
        t = self.t
        states = self.spec.modules[k].states
        out = [{} for _ in states]
        orders = [(t.TRANSITIONS[k][p], _compiled_priorities(self.spec, st), st.complete)
                  for p, st in enumerate(states)]
        vectors = t.VECTORS[k]
        for lv, ctx, chosen in self.domain(self.uses[k]):
            key = tuple(f(lv, ctx) if f is not None else None for f in keys)
            cache = {}
            for p, (transitions, priorities, complete) in enumerate(orders):
                self.stats.readings += 1
                true = [j for j, (_, g, _) in enumerate(transitions) if g(lv, None)]
                posts = []
                for j in true:
                    target, _, ticks = transitions[j]
                    posts.append(target)
                    if not ticks:      # fires for sure; with `for N ticks` it may not have yet
                        break
                else:
                    posts.append(p)
                for a, b in itertools.combinations(true, 2):
                    if priorities[a] == priorities[b]:
                        self.overlaps.setdefault((k, p, a, b), chosen)
                if complete and not true:
                    self.incomplete.setdefault((k, p), chosen)
                for q in posts:
                    if q not in cache:
                        cache[q] = vectors[q](lv, ctx)
                    out[p].setdefault((q, cache[q], key), chosen)
        return out

    # ------------------------------------------------------------ 2. reachability
    def truths(self, g_index: int | None, states) -> set[bool]:
        """The values a guard can take with the module states fixed (None: any of `options`)
        and the readings free."""
        if g_index is None:
            return {True}
        sensors, modules = self.low.guard_reads[g_index]
        key = (g_index, None if states is None else tuple(states[k] for k in sorted(modules)))
        if key not in self.truth_cache:
            fn = getattr(self.t, f"_g{g_index}")
            seen = set()
            for full in [states] if states is not None else self.any_states(sorted(modules)):
                for lv, _, _ in self.domain(sensors):
                    self.steps += 1
                    if self.steps > MAX_STEPS:
                        raise _TooBig("guard evaluations")
                    seen.add(bool(fn(lv, full)))
                    if len(seen) == 2:
                        break
                if len(seen) == 2:
                    break
            self.truth_cache[key] = seen
        return self.truth_cache[key]

    def any_states(self, read):
        """Every combination of the states the modules in `read` may be in (`options`), the
        others at their initial state: lazily, as a guard may read many modules."""
        for chosen in itertools.product(*(self.options[k] for k in read)):
            full = list(self.t.INITIAL_STATES)
            for k, q in zip(read, chosen):
                full[k] = q
            yield full

    def mode_chains(self, mode: int, pending: frozenset, states) -> set[int]:
        t, finals = self.t, set()

        def walk(current, unused, visited):
            for target, event, guard, ticks in t.MODE_TRANSITIONS[current]:
                if event is not None and event not in unused:
                    continue
                values = self.truths(None if guard is None else int(guard.__name__[2:]), states)
                if True in values:
                    if target in visited:
                        finals.add(target)
                    else:
                        walk(target, unused - {event}, visited | {target})
                if values == {True} and not ticks:
                    return          # this one surely fires: the ones after it are never tried
            finals.add(current)

        walk(mode, pending, {mode})
        return finals

    def module_options(self) -> list[tuple[int, ...]]:
        """Per module, the states its own transitions reach from its initial state."""
        options = []
        for k, initial in enumerate(self.t.INITIAL_STATES):
            seen, frontier = {initial}, [initial]
            while frontier:
                for q, _, _ in self.outcomes[(k, frontier.pop())]:
                    if q not in seen:
                        seen.add(q)
                        frontier.append(q)
            options.append(tuple(sorted(seen)))
        return options

    def reachable(self, per_module: bool = False):
        """Decision-time situations: (mode, the states each module may be in, (mode, events
        pending) before the mode machine ran), for the mission not yet complete.

        Jointly (the default), a configuration is (mode, every module's state, mission done?,
        events pending), explored from the initial one. Module by module, the fallback when
        that is too many, each module may be in any state its own transitions reach from its
        initial state (it keeps its state while off), alongside any state of the others, so
        only (mode, done?, pending) is explored. That over-approximates the joint search: what
        it proves holds, at the price of counterexamples that may not arise (each is replayed
        on the compiled controller and marked so).
        """
        t = self.t
        posts = {kp: sorted({q for q, _, _ in outs}) for kp, outs in self.outcomes.items()}
        start = (t.INITIAL_MODE, None if per_module else tuple(t.INITIAL_STATES), False, frozenset())
        seen, frontier, decisions = {start}, [start], {}
        advance = t.MISSION[2] if t.MISSION else None
        # The receivers of the mission's landmark sensor see only the leg's landmark, so a goal
        # event carrying their ID always names the target: it ends the leg or the mission.
        # Carried from any other sensor, it may also match nothing.
        carriers = {(e, payload == t.MISSION[0]) for k in range(len(t.MODULES))
                    for st in t.EMITS[k] for e, payload, _ in st} if t.MISSION else set()
        may_miss = (advance, False) in carriers

        def successors(on, states):
            """(module states after the tick, events they may emit) for the modules on."""
            if states is None:
                yield None, sorted({e for k in on for q in self.options[k] for e, _, _ in t.EMITS[k][q]})
                return
            for choice in itertools.product(*(posts[(k, states[k])] for k in on)):
                self.steps += 1
                if self.steps > MAX_STEPS:
                    raise _TooBig("module-state combinations")
                new = list(states)
                for k, q in zip(on, choice):
                    new[k] = q
                yield tuple(new), sorted({e for k in on for e, _, _ in t.EMITS[k][new[k]]})

        while frontier:
            mode, states, done, pending = frontier.pop()
            for m2 in sorted(self.mode_chains(mode, pending, states)):
                decisions.setdefault((m2, states, done), (mode, pending))
                for new, emitted in successors(t.MODES_ON[m2], states):
                    for mask in itertools.product((False, True), repeat=len(emitted)):
                        events = {e for e, keep in zip(emitted, mask) if keep}
                        endings = [(done, set())]
                        if advance in events and not done:
                            endings = [(False, {"leg"}), (True, {"complete"})] + (endings if may_miss else [])
                        for done2, extra in endings:
                            nxt = (m2, new, done2, frozenset(events | extra))
                            if nxt not in seen:
                                seen.add(nxt)
                                frontier.append(nxt)
        self.stats.configurations = len(seen)
        return [(mode, tuple(self.options) if per_module else tuple((q,) for q in states), before)
                for (mode, states, done), before in sorted(decisions.items(), key=lambda x: (x[0][0], x[0][1] or (), x[0][2]))
                if not done]

    # ------------------------------------------------------------ 3. properties
    def property_key(self, prop):
        """(sensors the verdict reads, key_of(lv, ctx) → what of them matters) for one property."""
        if isinstance(prop, m.NeverSelects):
            if prop.each is None:
                fixed = frozenset(self.low.directions.index(d) for d in prop.directions)
                return frozenset(), (lambda lv, ctx: fixed)
            k, elements, n, op = self.each_test(prop)
            test, guarded = _CMP[op], self.t.GUARDED[k]
            return frozenset({k}), (lambda lv, ctx: frozenset(guarded[e] for e in elements if test(lv[k][e], n)))
        sensors, _ = self.low.guard_reads[self.low.property_guards[self.spec.properties.index(prop)]]
        order = sorted(sensors)
        return frozenset(sensors), (lambda lv, ctx: tuple(lv[s] for s in order))

    def decide(self, i, prop, situations):
        """A counterexample to property i in some situation, or None.

        situations: (mode, the states each module may be in before the tick, (mode, events
        pending) before the mode machine ran), as `reachable` gives.
        """
        t, size = self.t, len(self.low.directions)
        sensors, rule = self.property_key(prop)
        never = isinstance(prop, m.NeverSelects)
        guard = None if never else getattr(t, f"_g{self.low.property_guards[i]}")
        wanted = None if never else frozenset(self.low.directions.index(d) for d in prop.directions)
        # modules switched off whose state a verdict may read: their states are enumerated too
        read = set(self.low.guard_reads[self.low.property_guards[i]][1]) if guard is not None else set()
        if self.arbiter == "subsumption":
            read |= {k for _, g in self.low.layers if g is not None for k in self.low.guard_reads[g][1]}
        for mode, options, before in situations:
            on = t.MODES_ON[mode]
            off = [k for k in range(len(options)) if k not in on and k in read and len(options[k]) > 1]
            covered = set().union(*(self.uses[k] for k in on)) if on else set()
            free = sensors - covered   # read by the property, by no module switched on
            for d in range(size):
                if wanted is not None and d not in wanted:
                    continue
                lists = []
                for k in on:
                    owns = never and bool(sensors & self.uses[k])
                    lists.append([(key, w, p) for p in options[k] for key, w in self.projected[(i, k, p)]
                                  if key[1][d] >= 0 and (not owns or d in key[2])])
                if any(not x for x in lists):
                    continue        # d is vetoed (or never forbidden) in every such situation
                lists += [[(None, {}, p) for p in options[k]] for k in off]
                for combo in itertools.product(*lists):
                    self.stats.combinations += 1
                    if self.stats.combinations > MAX_STEPS:
                        raise _TooBig("combinations of module outcomes")
                    pre = [states[0] for states in options]
                    post = list(pre)
                    for k, (key, _, p) in zip(list(on) + off, combo):
                        pre[k] = p
                        post[k] = key[0] if key is not None else p
                    chosen = combo[:len(on)]
                    witness = {s: v for _, w, _ in chosen for s, v in w.items()}
                    f = combine_all([key[1] for key, _, _ in chosen], size)
                    best = select(f, t.FRONT_ORDER) if self.arbiter == "potential" else \
                        self.subsumption_choice(on, chosen, post, witness)
                    if best != d:
                        continue
                    bad = self.breaks(never, d, guard, rule, witness, free, post)
                    if bad is not None:
                        return self.counterexample(prop, mode, post, on, chosen, f, d, bad,
                                                   {"mode": before[0], "pending": before[1], "states": tuple(pre)})
        return None

    def breaks(self, never, d, guard, rule, witness, free, post):
        """A full reading (adding the free sensors) under which selecting d breaks the property."""
        for lv, ctx, chosen in self.domain(free):
            full = {**witness, **chosen}
            lv, ctx, _ = self.assemble(full)
            if never and d in rule(lv, ctx):
                return full
            if not never and not guard(lv, post):
                return full
        return None

    def subsumption_choice(self, on, combo, post, witness):
        lv, _, _ = self.assemble(witness)
        vectors = {k: key[1] for k, (key, _, _) in zip(on, combo)}
        for k, guard in self.t.LAYERS:
            if k in vectors and (guard is None or guard(lv, post)):
                return select(vectors[k], self.t.FRONT_ORDER)
        return None

    def counterexample(self, prop, mode, post, on, combo, f, d, reading, before):
        t, low = self.t, self.low
        case = {"property": prop, "before": before, "mode": mode, "states": tuple(post),
                "levels": reading, "selects": low.directions[d]}
        self.stats.counterexamples.append(case)
        replayed = replay(self.t, self.low, case, self.arbiter)
        notes = [f"mode {t.MODES[mode]}; " + ", ".join(
            f"{t.MODULES[k]} in {t.STATE_NAMES[k][post[k]]}" for k in range(len(t.MODULES)))]
        notes.append("levels: " + self.show_levels(reading))
        for k, (key, _, _) in zip(on, combo):
            notes.append(f"vector {t.MODULES[k]}: " + _show(low.directions, key[1]))
        notes.append("F: " + _show(low.directions, f))
        notes.append(f"selects {low.directions[d]}")
        if replayed.direction == low.directions[d] and replayed.mode == t.MODES[mode]:
            notes.append("confirmed: the compiled controller, put in this situation, selects "
                         f"{replayed.direction} ({replayed.behavior})")
        else:
            notes.append("not reproduced by the compiled controller: the reachability analysis "
                         "over-approximates, so this situation may not arise")
        return Diagnostic(ERROR, f"property fails: {_describe(prop)}", prop.span,
                          "the selected direction breaks it in a reachable situation", tuple(notes))

    def show_levels(self, chosen):
        parts = []
        for k, value in sorted(chosen.items()):
            s = self.low.sensors[k]
            if s["kind"] == "compass":
                parts.append(f"{s['name']}: the leg lies {'nowhere' if value is None else self.low.directions[value]}")
            else:
                parts.append(f"{s['name']} = [{', '.join(s['levels'][x] for x in value)}]")
        return "; ".join(parts)

    # ------------------------------------------------------------ all of it
    def run(self, arbiter: str | None = None) -> list[Diagnostic]:
        self.arbiter = arbiter or self.t.DEFAULT_ARBITER
        props = list(self.spec.properties)
        keys = [self.property_key(p) for p in props]
        self.outcomes, self.projected = {}, {}
        self.stats.represented = sum(self.domain_size(k, reduced=False) for k in range(len(self.spec.modules)))
        for k, low in enumerate(self.low.modules):
            # a module's outcomes carry the property keys only of the sensors it reads itself
            fns = [rule if sensors & self.uses[k] else None for sensors, rule in keys]
            for p, outs in enumerate(self.module_outcomes(k, fns)):
                self.outcomes[(k, p)] = outs
                for i in range(len(props)):
                    merged = {}
                    for (q, v, key), w in outs.items():
                        merged.setdefault((q, v, key[i]), w)
                    self.projected[(i, k, p)] = list(merged.items())
        self.report_guards()
        self.options = self.module_options()
        try:
            situations = self.situations()
            for i, prop in enumerate(props):
                found = self.decide(i, prop, situations)
                if found is not None:
                    self.out.append(found)
        except _TooBig as e:
            where = props[0].span if props else self.spec.modules[0].span
            self.out.append(Diagnostic(
                WARNING, f"the exhaustive checks stopped after {MAX_STEPS:,} {e}: the reachable situations "
                         f"of {len(self.spec.modules)} modules are too many, so the spec's properties are "
                         "not verified", where,
                "the guard checks of each module above still hold; fewer modules switched on together "
                "in a mode make the search smaller"))
        return self.out

    def situations(self):
        """`reachable`, jointly while the modules' states combine into few enough
        configurations, else module by module."""
        self.steps = 0
        if math.prod(map(len, self.options)) <= JOINT_STATES:
            try:
                return self.reachable()
            except _TooBig:
                self.steps = 0
        self.stats.per_module = True
        return self.reachable(per_module=True)

    def report_guards(self):
        for (k, p, a, b), chosen in sorted(self.overlaps.items(), key=lambda x: x[0]):
            mod = self.spec.modules[k]
            state = mod.states[p]
            first, second = _in_source_order(self.spec, state, (a, b))
            self.out.append(Diagnostic(
                WARNING, f"in state `{state.name}` of `{mod.name}`, the transitions to `{first.target}` and "
                         f"`{second.target}` can both fire, and neither has a higher priority",
                second.span, "give one a higher `priority`, or make the guards exclusive",
                (f"for example: {self.show_levels(chosen)} (the first in source order wins)",)))
        for (k, p), chosen in sorted(self.incomplete.items()):
            state = self.spec.modules[k].states[p]
            self.out.append(Diagnostic(
                ERROR, f"state `{state.name}` is declared complete, but on some readings no transition fires",
                state.span, "add a transition for them, or drop `complete`",
                (f"for example: {self.show_levels(chosen)}",)))


_CMP = {"==": lambda a, b: a == b, "!=": lambda a, b: a != b, "<=": lambda a, b: a <= b,
        ">=": lambda a, b: a >= b, "<": lambda a, b: a < b, ">": lambda a, b: a > b}


def _compiled_priorities(spec: m.Spec, state: m.State) -> list[int]:
    """The priorities of the state's transitions, in the order the controller tries them."""
    return [spec.value(state.transitions[i].priority) if state.transitions[i].priority is not None else 0
            for i in priority_order(spec, state.transitions)]


def _in_source_order(spec: m.Spec, state: m.State, pair):
    order = priority_order(spec, state.transitions)
    a, b = sorted(order[j] for j in pair)
    return state.transitions[a], state.transitions[b]


def _show(directions, values) -> str:
    return ", ".join(f"{d} {v}" for d, v in zip(directions, values))


def _describe(prop) -> str:
    return declaration(prop).replace("assert ", "", 1)


def concrete_readings(low, levels: dict) -> dict:
    """Readings in real units that the controller classifies into these levels."""
    readings = {}
    for k, s in enumerate(low.sensors):
        value = levels.get(k)
        if s["kind"] == "compass":
            peak = value if value is not None else 0
            readings[s["name"]] = low.angles[peak] % 360    # the leg bears 0 in `replay`
        elif s["kind"] == "distance":
            cuts = s["thresholds"]
            chosen = value if value is not None else (0,) * s["count"]
            readings[s["name"]] = [cuts[j] - 1 if j < len(cuts) else cuts[-1] + 10 for j in chosen]
        else:
            chosen = value if value is not None else (0,) * s["count"]
            readings[s["name"]] = [None if j == 0 else {"beam": ("wide", "short")[j - 1], "id": 1}
                                   for j in chosen]
    return readings


def replay(tables, low, case, arbiter):
    """Put a fresh compiled controller in the counterexample's situation and step it once."""
    from ..runtime.engine import Engine

    compass = [k for k, s in enumerate(low.sensors) if s["kind"] == "compass"]
    aimed = any(case["levels"].get(k) is not None for k in compass)
    # the leg to landmark 1, bearing 0 when the situation has a leg bearing at all
    controller = type("Checked", (Engine,), {"TABLES": tables})(
        {"route": [0, 1], "bearings": {"0-1": 0} if aimed else {}}, arbiter)
    before = case["before"]
    controller.mode = before["mode"]
    controller.pending = before["pending"]
    controller.states = list(before["states"])
    controller.counters = [[0] * len(tables.TRANSITIONS[k][s]) for k, s in enumerate(controller.states)]
    controller.mode_counters = [0] * len(tables.MODE_TRANSITIONS[controller.mode])
    return controller.step(concrete_readings(low, case["levels"]))


MAX_READINGS = 2_000_000     # per module, tried: beyond this the exhaustive checks would take minutes


def verify(spec: m.Spec, arbiter: str | None = None) -> tuple[list[Diagnostic], Stats]:
    """Exhaustive guard checks and the spec's properties; see the module docstring."""
    v = _Verifier(spec)
    for k, mod in enumerate(spec.modules):
        n = v.domain_size(k)
        if n > MAX_READINGS:
            return [Diagnostic(WARNING, f"module `{mod.name}` meets {v.domain_size(k, reduced=False):,} combinations of "
                                        f"state and sensor levels ({n:,} to try): too many to check "
                                        "exhaustively, so its guards and the spec's properties are not verified",
                               mod.span, "fewer elements or levels per sensor, or guards that compare "
                               f"fewer levels, bring it under {MAX_READINGS:,}")], Stats()
    return v.run(arbiter), v.stats
