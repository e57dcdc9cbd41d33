"""Exhaustive checks over the finite sensor-level domain, with the compiled spec's own tables.

Sensor readings reach the controller only as levels (4 per distance sensor in the paper,
none/wide/short per receiver) and, for a compass, as the direction the leg's bearing
falls in, so every situation a module can meet is in a finite product. The checks run the
compiled guard and vector functions (`pfc.codegen.load_tables`) and the runtime's ⊕ and
selection. The robot runs step.py, generated from the same lowered spec and held to these
tables decision for decision by tests/test_specialise.py.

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
   every vector, F and the selected direction.
4. **Confirmation.** The over-approximations may reach situations, and combine outcomes, that
   cannot arise, so the first counterexample met may be spurious while a later one is real:
   `decide` goes on through the candidates until the compiled controller confirms one, and
   calls one possibly spurious only when none is. Forcing a controller into a situation
   assumes the situation can arise; readings from power-on that drive a fresh controller into
   the failing decision assume nothing, so those are looked for first and kept with the
   counterexample (`"trace"`). They come from running the controller itself, breadth first
   (`_Runs`), on the witness readings of step 1: a path of the abstract search would often
   take a step no reading makes, since it lets mode and module guards go either way apart;
   and the witnesses, told apart only by what can change the controller's state, are few.
   Only without such a run is the controller forced into the situation and stepped once.
   Cheap tests (the mode machine and the modules' transitions on the reading) discard most
   spurious candidates before a tick is run. MAX_TICKS controller ticks per property and
   HUNT_SITUATION combinations per situation bound the search; it depends on no hash order
   or clock, so the same spec gives the same counterexample.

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
from ..runtime.engine import Engine
from ..runtime.pf import combine_all, select


@dataclass
class Stats:
    readings: int = 0          # (state, reading) pairs tried per module
    represented: int = 0       # (state, reading) pairs those stand for (see `level_choices`)
    configurations: int = 0    # abstract configurations reached
    combinations: int = 0      # module-outcome combinations examined for properties
    per_module: bool = False   # reachability taken module by module (too many configurations)
    counterexamples: list = None   # one dict per failed property, replayable (see `replay`, "trace")
    ticks: int = 0             # compiled-controller ticks run to confirm counterexamples
    proved: list = None        # the properties that hold, as declared (`pfc check` reports them)

    def __post_init__(self):
        self.counterexamples, self.proved = [], []


MAX_STEPS = 300_000         # abstract successor expansions and guard evaluations, or property combinations, at most
JOINT_STATES = 20_000       # more combinations of module states than this: search module by module
MAX_TICKS = 20_000          # per failed property, compiled-controller ticks to confirm it (8 witness readings
                            # sorted, 8 controller states looked at or a mode machine run count as one)
HUNT_SITUATION = 2_000      # past a property's first counterexample, combinations examined per situation for a confirmed one
MAX_FREE = 4_096            # readings tried, in runs from power-on, of the sensors only mode guards read


class _TooBig(Exception):
    """The exhaustive search would take too long; what was not decided is said in a warning."""


class _Verifier:
    def __init__(self, spec: m.Spec, low=None):
        self.spec = spec
        self.low = low or lower(spec)
        self.t = load_tables(self.low)
        self.stats = Stats()
        self.out: list[Diagnostic] = []
        names = [s["name"] for s in self.low.sensors]
        self.uses = [frozenset(names.index(u) for u in mod.uses) for mod in spec.modules]
        self.truth_cache: dict = {}
        self.overlaps: dict = {}
        self.incomplete: dict = {}
        self.carried = self.property_tests()
        self.choices = self.level_choices(self.low.level_tests)
        self.priorities = [[_compiled_priorities(spec, st) for st in mod.states] for mod in spec.modules]
        # every sensor at its first level, as `assemble` starts from
        self.first_lv = tuple((0, -1) if s["kind"] == "compass" else (0,) * s["count"] for s in self.low.sensors)
        self.first_ctx = (None,) * (len(self.low.sensors) + 1)
        self.compass = max((k for k, s in enumerate(self.low.sensors) if s["kind"] == "compass"), default=None)
        # each module's readings need tell apart only the levels its own code compares (and the
        # properties its outcomes carry); the other elements of its sensors are one class
        self.module_choices = [self.level_choices(self.low.module_tests.get(k, {})) for k in range(len(spec.modules))]

    def property_tests(self) -> list[tuple[frozenset, dict]]:
        """Per property: (the sensors its verdict reads, the comparisons it makes of them)."""
        out = []
        for i, prop in enumerate(self.spec.properties):
            if isinstance(prop, m.NeverSelects) and prop.each is not None:
                k, elements, n, op = self.each_test(prop)
                out.append((frozenset({k}), {(k, e): {(op, n)} for e in elements}))
            elif isinstance(prop, m.SelectsOnlyWhen):
                g = self.low.property_guards[i]
                out.append((self.low.guard_reads[g][0], self.low.module_tests.get("properties", {})))
        return out

    def level_choices(self, tests) -> dict[int, list[tuple[int, ...]]]:
        """Per distance sensor, per element: the levels worth trying, one from each class of
        levels that no comparison in `tests` tells apart.

        Guards, vectors and properties read a distance level only by comparing it with a
        constant (`lower._Lower.test`), so two levels that agree on every comparison made of
        that element give the same guards, vectors and verdicts. Landmark levels also decide
        which receiver names the landmark, so all of theirs are tried.
        """
        tests = _merge(tests, *(t for _, t in self.carried))
        choices = {}
        for k, s in enumerate(self.low.sensors):
            if s["kind"] != "distance":
                continue
            per = []
            for e in range(s["count"]):
                first = {}
                for level in range(len(s["levels"])):
                    agrees = tuple(m.COMPARE[op](level, n) for op, n in sorted(tests.get((k, e), ())))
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
            elif reduced and j in self.module_choices[k]:
                for levels in self.module_choices[k][j]:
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

    def guarded(self, prop: m.NeverSelects) -> list[tuple[int, ...]]:
        """Per element, the direction indices it guards through the property's selection: a
        group's own guards if it gives some, else the sensor's."""
        directions = self.low.directions
        return [tuple(directions.index(x) for x in names) for names in self.spec.guards_of(prop.each.select)]

    # ------------------------------------------------------------ the reading domain
    def domain(self, sensors, choices=None):
        """Every combination of levels of these sensors, as (lv, ctx, {sensor: levels}); with
        `choices`, only the levels those tell apart (else every comparison anywhere)."""
        for chosen in self.combinations(sensors, choices):
            yield self.assemble(chosen)

    def combinations(self, sensors, choices=None):
        """`domain`'s {sensor: levels}, not assembled."""
        parts = [[(k, x) for x in values] for k, values in self.sensor_values(sensors, choices)]
        for combo in itertools.product(*parts):
            yield dict(combo)

    def levels_tried(self, sensors, choices=None):
        """Per sensor, in order: (k, per element the levels tried, whole?). A compass is one
        element whose levels are the leg's directions (None: no leg), its value not a tuple."""
        choices = self.choices if choices is None else choices
        out = []
        for k in sorted(sensors):
            s = self.low.sensors[k]
            if s["kind"] == "compass":
                out.append((k, [[None] + list(range(len(self.low.directions)))], True))
            else:
                out.append((k, choices.get(k) or [range(len(s["levels"]))] * s["count"], False))
        return out

    def sensor_values(self, sensors, choices=None):
        """Per sensor, in order: (k, every value it takes), as `combinations` combines them."""
        return [(k, list(elements[0]) if whole else list(itertools.product(*elements)))
                for k, elements, whole in self.levels_tried(sensors, choices)]

    def assemble(self, chosen: dict):
        """lv and ctx as the engine builds them; sensors not chosen read their first level."""
        t, lv, ctx = self.t, list(self.first_lv), list(self.first_ctx)
        for k, value in chosen.items():
            kind = self.low.sensors[k]["kind"]
            if kind == "compass":
                lv[k] = (0, -1 if value is None else value)   # (heading, the leg's direction)
            elif value is not None:
                lv[k] = value
                if kind == "landmark" and any(value):
                    ctx[k + 1] = (t.GUARDED[k][t.strongest(k, value)][0], 1)
        if self.compass is not None:
            ctx[0] = chosen.get(self.compass)      # the last compass's leg direction, as the engine has it
        return tuple(lv), ctx, chosen

    # ------------------------------------------------------------ 1. per module, per state
    def module_outcomes(self, k: int, keys):
        """Per state p of module k: {(post state, vector, property keys): witness} over every reading.

        keys: per property, its `property_key` if the module reads a sensor of its verdict, else None.
        One pass over the readings serves every state: the readings and vectors are the costly
        part. Each distinct guard of the module is evaluated once per reading, each state's
        transitions that hold once per combination of the guards' truths, each vector once per
        class of readings it can tell apart (`vector_classes`), and each property key once per
        class of the levels it reads. The classes of a reading are the elements' classes taken
        together, so itertools.product makes them beside the readings, in the same order. A
        reading whose guards' truths, vector class and property keys all came before adds nothing.
        """
        t = self.t
        states = self.spec.modules[k].states
        out = [{} for _ in states]
        guards = []                     # the distinct guard functions of the module's transitions
        orders = []
        for p, st in enumerate(states):
            transitions = t.TRANSITIONS[k][p]
            for _, g, _ in transitions:
                if g not in guards:
                    guards.append(g)
            orders.append(tuple(guards.index(g) for _, g, _ in transitions))
        tried = self.levels_tried(self.uses[k], self.module_choices[k])
        sensors = [j for j, _, _ in tried]
        values = [values for _, values in self.sensor_values(self.uses[k], self.module_choices[k])]
        atoms = [(j, None if whole else e, levels) for j, elements, whole in tried for e, levels in enumerate(elements)]
        vector_class = self.vector_classes(k)
        rules = [(key[1], [[key[2](j, e, x) for x in levels] for j, e, levels in atoms])
                 for key in keys if key is not None]
        classes = [itertools.product(*[[vector_class(j, e, x) for x in levels] for j, e, levels in atoms])]
        classes += [itertools.product(*per_atom) for _, per_atom in rules]
        key_memos = [{} for _ in rules]
        where = [i for i, key in enumerate(keys) if key is not None]
        plain = all(self.low.sensors[j]["kind"] == "distance" for j in sensors)
        first_ctx = list(self.first_ctx)
        vectors, memos = t.VECTORS[k], [{} for _ in states]
        by_truth = {}                   # every guard's truth -> each state's posts
        done = set()                    # (truth, vector class, property keys) met
        count = 0
        for vals, vector_seen, *seen in zip(itertools.product(*values), *classes):
            count += 1
            if plain:               # `assemble`, without the compass and landmarks it need not handle
                lv = list(self.first_lv)
                for j, x in zip(sensors, vals):
                    lv[j] = x
                lv, ctx = tuple(lv), first_ctx
            else:
                lv, ctx, _ = self.assemble(dict(zip(sensors, vals)))
            truth = tuple([g(lv, None) for g in guards])
            key = [None] * len(keys)
            for i, (rule, _), memo, c in zip(where, rules, key_memos, seen):
                found = memo.get(c)
                if found is None:
                    found = memo[c] = rule(lv, ctx)
                key[i] = found
            key = tuple(key)
            if (truth, vector_seen, key) in done:
                continue
            done.add((truth, vector_seen, key))
            chosen = dict(zip(sensors, vals))
            fired = by_truth.get(truth)
            if fired is None:
                fired = by_truth[truth] = [self.fired(k, p, tuple([bool(truth[g]) for g in used]), chosen)
                                           for p, used in enumerate(orders)]
            for p, posts in enumerate(fired):
                for q in posts:
                    v = memos[q].get(vector_seen)
                    if v is None:
                        v = memos[q][vector_seen] = vectors[q](lv, ctx)
                    out[p].setdefault((q, v, key), chosen)
        self.stats.readings += len(states) * count
        return out

    def vector_classes(self, k: int):
        """class(sensor, element, level): what module k's vectors can tell apart of one
        element's level. They read a distance level only by comparing it (`lower._Lower.test`,
        as `vector_tests` records), so its levels count by their comparisons' outcomes; other
        sensors' levels count whole, and so does the context (`assemble`), which is made of them."""
        tests = self.low.vector_tests.get(k, {})

        def vector_class(j, e, level):
            if self.low.sensors[j]["kind"] != "distance":
                return level
            return tuple(m.COMPARE[op](level, n) for op, n in sorted(tests.get((j, e), ())))
        return vector_class

    def fired(self, k: int, p: int, bits, chosen) -> list[int]:
        """The states module k may be in after a tick in state p whose transitions' guards are
        `bits`; the first reading `chosen` met with these bits witnesses an overlap of equal
        priorities, or a `complete` state that no transition leaves."""
        st = self.spec.modules[k].states[p]
        transitions = self.t.TRANSITIONS[k][p]
        priorities = self.priorities[k][p]
        true = [j for j, b in enumerate(bits) if b]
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
        if st.complete and not true:
            self.incomplete.setdefault((k, p), chosen)
        return posts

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

        # What a tick leads to from (mode after the mode machine, states, done?) does not depend
        # on the events that were pending: the configurations it gives are all seen after its
        # first expansion. Each later one is only charged to MAX_STEPS, as if expanded again,
        # so that the search gives up exactly where it would.
        expanded = {}
        while frontier:
            mode, states, done, pending = frontier.pop()
            for m2 in sorted(self.mode_chains(mode, pending, states)):
                decisions.setdefault((m2, states, done), (mode, pending))
                charged = expanded.get((m2, states, done))
                if charged is not None:
                    self.steps += charged
                    if self.steps > MAX_STEPS:
                        raise _TooBig("module-state combinations")
                    continue
                steps = self.steps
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
                expanded[(m2, states, done)] = self.steps - steps
        self.stats.configurations = len(seen)
        return [(mode, tuple(self.options) if per_module else tuple((q,) for q in states), before)
                for (mode, states, done), before in sorted(decisions.items(), key=lambda x: (x[0][0], x[0][1] or (), x[0][2]))
                if not done]

    # ------------------------------------------------------------ 3. properties
    def property_key(self, prop):
        """(sensors the verdict reads, key_of(lv, ctx) → what of them matters, class(sensor,
        element, level) → what of one element's level key_of reads) for one property."""
        if isinstance(prop, m.NeverSelects):
            if prop.each is None:
                fixed = frozenset(self.low.directions.index(d) for d in prop.directions)
                return frozenset(), (lambda lv, ctx: fixed), (lambda j, e, level: None)
            k, elements, n, op = self.each_test(prop)
            guarded = self.guarded(prop)
            test, sets = m.COMPARE[op], {}
            holds = tuple(test(level, n) for level in range(len(self.low.sensors[k]["levels"])))

            def forbidden(lv, ctx):      # the directions guarded by an element the test holds for
                row = lv[k]
                hits = tuple([holds[row[e]] for e in elements])
                found = sets.get(hits)
                if found is None:
                    found = sets[hits] = frozenset(d for e, hit in zip(elements, hits) if hit for d in guarded[e])
                return found
            selected = frozenset(elements)
            return frozenset({k}), forbidden, (lambda j, e, level: holds[level] if j == k and e in selected else None)
        sensors, _ = self.low.guard_reads[self.low.property_guards[self.spec.properties.index(prop)]]
        order = sorted(sensors)
        return frozenset(sensors), (lambda lv, ctx: tuple(lv[s] for s in order)), \
            (lambda j, e, level: level if j in sensors else None)

    def candidates(self, i, prop, situations, cap=(None,)):
        """Every combination of module outcomes, in some situation, whose selected direction
        breaks property i, in a fixed order: (mode, post states, modules on, their outcomes, F,
        direction, full reading, before).

        situations: (mode, the states each module may be in before the tick, (mode, events
        pending) before the mode machine ran), as `reachable` gives. cap[0], when set, is the
        most combinations examined per situation from then on (`decide`'s search).
        """
        for mode, options, before in situations:
            yield from self.situation_candidates(i, prop, mode, options, before, cap)

    def situation_candidates(self, i, prop, mode, options, before, cap):
        t, size = self.t, len(self.low.directions)
        sensors, rule, _ = self.keys[i]
        never = isinstance(prop, m.NeverSelects)
        guard = None if never else getattr(t, f"_g{self.low.property_guards[i]}")
        wanted = None if never else frozenset(self.low.directions.index(d) for d in prop.directions)
        read = self.verdict_reads(i)
        on = t.MODES_ON[mode]
        off = [k for k in range(len(options)) if k not in on and k in read and len(options[k]) > 1]
        covered = set().union(*(self.uses[k] for k in on)) if on else set()
        free = sensors - covered   # read by the property, by no module switched on
        potential = self.arbiter == "potential"
        tried = 0
        for d in range(size):
            if wanted is not None and d not in wanted:
                continue
            lists = []
            for k in on:
                owns = never and bool(sensors & self.uses[k])
                memo = (i, k, options[k], d, owns)      # the same for every situation with these options
                if memo not in self.candidate_lists:
                    self.candidate_lists[memo] = [(key, w, p) for p in options[k] for key, w in self.projected[(i, k, p)]
                                                  if key[1][d] >= 0 and (not owns or d in key[2])]
                lists.append(self.candidate_lists[memo])
            if any(not x for x in lists):
                continue        # d is vetoed (or never forbidden) in every such situation
            lists += [[(None, {}, p) for p in options[k]] for k in off]
            first = [states[0] for states in options]
            order = list(on) + off
            for combo in itertools.product(*lists):
                tried += 1
                if cap[0] is not None and tried > cap[0]:
                    return
                self.stats.combinations += 1
                self.charged += 1
                if self.charged > MAX_STEPS:
                    raise _TooBig("combinations of module outcomes")
                pre = list(first)
                post = list(first)
                for k, (key, _, p) in zip(order, combo):
                    pre[k] = p
                    post[k] = key[0] if key is not None else p
                chosen = combo[:len(on)]
                witness = {s: v for _, w, _ in chosen for s, v in w.items()}
                vectors = tuple([key[1] for key, _, _ in chosen])
                if vectors not in self.sums:          # the same vectors meet in many combinations
                    f = combine_all(vectors, size)
                    self.sums[vectors] = f, select(f, t.FRONT_ORDER) if potential else None
                f, best = self.sums[vectors]
                if not potential:
                    best = self.subsumption_choice(on, chosen, post, witness)
                if best != d:
                    continue
                bad = self.breaks(never, d, guard, rule, witness, free, post)
                if bad is not None:
                    yield (mode, tuple(post), on, chosen, f, d, bad,
                           {"mode": before[0], "pending": before[1], "states": tuple(pre)})

    def verdict_reads(self, i) -> set:
        """Modules whose state the verdict on property i reads besides those switched on: the
        property's guard and, under subsumption, the layers' guards."""
        guard = self.low.property_guards[i]
        read = set(self.low.guard_reads[guard][1]) if guard is not None else set()
        if self.arbiter == "subsumption":
            read |= {k for _, g in self.low.layers if g is not None for k in self.low.guard_reads[g][1]}
        return read

    def decide(self, i, prop, situations):
        """A counterexample to property i in some situation, or None.

        The abstract candidates are searched, in `candidates`' order, for one the compiled
        controller confirms: the first one a run from power-on realises is reported; failing
        that, the first one it reproduces when put in the situation; failing that, the first
        one, marked as possibly not arising. The search past the first candidate is charged
        neither to later properties' MAX_STEPS nor beyond this property's MAX_TICKS.
        """
        self.ticks = MAX_TICKS
        check = self.concrete_check(i, prop)
        first = forced = None
        spent, cap = self.charged, [None]
        try:
            for found in self.candidates(i, prop, situations, cap):
                case = self.case(prop, found)
                if first is None:
                    first, spent = (found, case, None), self.charged
                    cap[0] = HUNT_SITUATION
                ran = self.from_power_on(i, case, check)
                if ran is not None:
                    self.charged = spent
                    return self.counterexample(found, case, ("power-on",) + ran)
                if forced is None:
                    replayed = self.forced(i, case, check)
                    if replayed is not None:
                        forced = (found, case, ("forced", replayed))
                if self.ticks <= 0:
                    break           # nothing more can be replayed
        except _TooBig:
            if first is None:
                raise
        if first is None:
            return None
        self.charged = spent
        return self.counterexample(*(forced or first))

    # ------------------------------------------------------------ counterexamples, replayed
    def case(self, prop, found) -> dict:
        mode, post, _, _, _, d, reading, before = found
        return {"property": prop, "before": before, "mode": mode, "states": post, "levels": reading,
                "selects": self.low.directions[d], "mission": _mission(self.low, reading), "trace": None}

    def concrete_check(self, i, prop):
        """check(lv, direction index or None, post states): does this tick break property i?
        The property's own test, as `breaks` makes it, on what the compiled controller did."""
        t = self.t
        if isinstance(prop, m.NeverSelects):
            if prop.each is None:
                fixed = frozenset(self.low.directions.index(d) for d in prop.directions)
                return lambda lv, d, post: d in fixed
            k, elements, n, op = self.each_test(prop)
            test = m.COMPARE[op]
            guarded = self.guarded(prop)
            return lambda lv, d, post: any(d in guarded[e] and test(lv[k][e], n) for e in elements)
        guard = getattr(t, f"_g{self.low.property_guards[i]}")
        wanted = frozenset(self.low.directions.index(d) for d in prop.directions)
        return lambda lv, d, post: d in wanted and not guard(lv, post)

    def relevant(self, i, mode) -> list[int]:
        """The modules whose states decide the tick's outcome for property i in this mode: those
        switched on, those the mode guards read, those the verdict reads. The others' states
        cannot change the decision or the verdict."""
        return sorted(set(self.t.MODES_ON[mode]) | set(self.mode_reads) | self.verdict_reads(i))

    def realises(self, i, case, check, decision, lv, post) -> bool:
        """Whether a tick of the compiled controller is the candidate's: the same mode, the same
        states of the modules that matter, the same selection, and the property broken."""
        t, d = self.t, decision.direction
        if decision.mode != t.MODES[case["mode"]] or d != case["selects"]:
            return False
        if any(post[k] != case["states"][k] for k in self.relevant(i, case["mode"])):
            return False
        return check(lv, self.low.directions.index(d), post)

    def forced(self, i, case, check):
        """The decision of a fresh compiled controller put in the candidate's situation, if it
        realises the candidate (`replay`), else None."""
        before = case["before"]
        lv, _, _ = self.assemble(case["levels"])
        if self.chain_end(before["mode"], before["pending"], lv, before["states"]) != case["mode"]:
            return None             # the reading takes the mode machine elsewhere: a cheap, common miss
        controller = _situated(self.controller, self.low, case, self.arbiter)
        self.ticks -= 1
        self.stats.ticks += 1
        decision, lv, post = _tick(controller, concrete_readings(self.low, case["levels"]))
        return decision if self.realises(i, case, check, decision, lv, post) else None

    def chain_end(self, mode, pending, lv, states, counters=None) -> int:
        """The mode the engine's mode machine ends in on this reading (`Engine.step`, 2.), the
        current mode's `for N ticks` counters at `counters` (None: at 0, as in a forced replay)."""
        t, visited = self.t, {mode}
        while True:
            for j, (target, event, guard, ticks) in enumerate(t.MODE_TRANSITIONS[mode]):
                ok = (event is None or event in pending) and (guard is None or guard(lv, states))
                if ticks:
                    ok = ok and (counters[j] if counters else 0) + 1 >= ticks
                if ok:
                    pending = pending - {event}
                    mode, counters = target, None
                    break
            else:
                return mode
            if mode in visited:
                return mode
            visited.add(mode)

    def modules_follow(self, case, lv) -> bool:
        """Whether each module switched on, from its state before the tick, takes the candidate's
        transition on its reading (no `for N ticks` in the spec: the first guard that holds fires)."""
        t, pre = self.t, case["before"]["states"]
        for k in t.MODES_ON[case["mode"]]:
            q = next((target for target, g, _ in t.TRANSITIONS[k][pre[k]] if g(lv, pre)), pre[k])
            if q != case["states"][k]:
                return False
        return True

    def from_power_on(self, i, case, check):
        """(readings, decision): readings from power-on after which the compiled controller's
        last tick realises the candidate, or None.

        The runs (`_Runs`) are searched for a controller state whose modules that matter are in
        the candidate's states before the tick; its mode and events pending may differ from the
        candidate's (another way into the same mode) as long as the mode machine, on the
        candidate's reading, ends in the candidate's mode. Without `for N ticks` in the spec,
        the first such controller state decides: the tick's outcome depends on nothing else.
        """
        before, mode = case["before"], case["mode"]
        lv, _, _ = self.assemble(case["levels"])
        if not self.timed and not self.modules_follow(case, lv):
            return None             # the modules cannot all take these transitions on this reading
        runs = self.explorer(case["mission"])
        readings = concrete_readings(self.low, case["levels"])
        keep = tuple(self.relevant(i, mode))
        for n in runs.reach(keep, tuple(before["states"][k] for k in keep)):
            node = runs.nodes[n]
            self.looked += 1
            if self.looked % 8 == 0:
                self.ticks -= 1         # looking at 8 controller states costs about one tick
            if self.chain_of(node, lv) != mode:
                continue
            controller = _clone(node)
            self.ticks -= 1
            self.stats.ticks += 1
            decision, read, post = _tick(controller, readings)
            if self.realises(i, case, check, decision, read, post):
                case["before"] = {"mode": node.mode, "pending": node.pending, "states": tuple(node.states)}
                case["states"] = post
                case["trace"] = runs.trace(n) + [readings]
                return case["trace"], decision
            if not self.timed:
                return None
        return None

    def chain_of(self, node, lv) -> int:
        """`chain_end` for a controller state of the runs, remembered: many candidates ask it of
        the same few controller states."""
        key = (node.mode, node.pending, tuple(node.mode_counters), tuple(node.states[k] for k in self.mode_reads),
               tuple(lv[s] for s in self.mode_sensors))
        if key not in self.chains:
            self.ticks -= 1
            self.chains[key] = self.chain_end(node.mode, node.pending, lv, node.states, node.mode_counters)
        return self.chains[key]

    def explorer(self, mission):
        key = bool(mission["bearings"])
        if key not in self.explorers:
            self.explorers[key] = _Runs(self, mission)
        return self.explorers[key]

    def tick_choices(self, states):
        """The readings tried on a controller whose modules are in these states: one per
        combination of a choice from each group of modules sharing sensors (`factors`)."""
        for combo in itertools.product(*(self.factor_choices(j, states) for j in range(len(self.factors)))):
            chosen = {}
            for c in combo:
                chosen.update(c)
            yield chosen

    def factor_choices(self, j, states):
        """The witness readings of one group of modules (`factors`) in these states, one for
        each way they can set the group's transition guards, the mode guards reading its
        sensors and whether its receivers see a landmark: nothing else about a reading can
        change the controller's state."""
        modules, sensors, guards, landmarks = self.factors[j]
        key = (j, tuple(states[k] for k in modules), tuple(states[k] for k in self.mode_reads))
        if key not in self.choices_cache:
            if modules:
                pool = [w for k in modules for w in self.outcomes[(k, states[k])].values()]
            else:
                pool = [chosen for _, _, chosen in itertools.islice(self.domain(sensors), MAX_FREE)]
            self.ticks -= len(pool) // 8 + 1      # sorting 8 readings costs about one tick
            t, out = self.t, {}
            for w in pool:
                lv, ctx, _ = self.assemble(w)
                sig = (tuple(tuple(bool(g(lv, states)) for _, g, _ in t.TRANSITIONS[k][states[k]]) for k in modules),
                       tuple(bool(g(lv, states)) for g in guards),
                       tuple(ctx[s + 1] is None for s in landmarks))
                out.setdefault(sig, w)
            self.choices_cache[key] = list(out.values())
        return self.choices_cache[key]

    def reading_groups(self):
        """Modules that share a sensor read one reading together: (modules, sensors, mode guards
        reading those sensors, landmark sensors among them) per connected group, in module
        order, then the sensors only mode guards read (their readings: `domain`, at most MAX_FREE)."""
        t = self.t
        groups = []
        for k in range(len(self.spec.modules)):
            joined = [g for g in groups if g[1] & self.uses[k]]
            groups = [g for g in groups if g not in joined]
            groups.append((sorted({k}.union(*(g[0] for g in joined))), frozenset(self.uses[k]).union(*(g[1] for g in joined))))
        groups.sort(key=lambda g: g[0])
        mode_guards = sorted({int(g.__name__[2:]) for out in t.MODE_TRANSITIONS for _, _, g, _ in out if g is not None})
        used = set().union(*self.uses) if self.uses else set()
        only_modes = frozenset(s for g in mode_guards for s in self.low.guard_reads[g][0]) - used
        if only_modes:
            groups.append(([], only_modes))
        self.mode_reads = sorted({k for g in mode_guards for k in self.low.guard_reads[g][1]})
        self.mode_sensors = sorted({s for g in mode_guards for s in self.low.guard_reads[g][0]})
        self.timed = any(ticks for out in t.MODE_TRANSITIONS for *_, ticks in out) or \
            any(ticks for per in t.TRANSITIONS for state in per for *_, ticks in state)
        return [(modules, sensors,
                 [getattr(t, f"_g{g}") for g in mode_guards if self.low.guard_reads[g][0] & sensors],
                 sorted(s for s in sensors if self.low.sensors[s]["kind"] == "landmark"))
                for modules, sensors in groups]

    def breaks(self, never, d, guard, rule, witness, free, post):
        """A full reading (adding the free sensors) under which selecting d breaks the property."""
        for chosen in self.combinations(free) if free else ({},):
            full = {**witness, **chosen} if chosen else witness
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

    def counterexample(self, found, case, verdict):
        t, low = self.t, self.low
        mode, _, on, combo, f, d, reading, _ = found
        post = case["states"]
        self.stats.counterexamples.append(case)
        notes = [f"mode {t.MODES[mode]}; " + ", ".join(
            f"{t.MODULES[k]} in {t.STATE_NAMES[k][post[k]]}" for k in range(len(t.MODULES)))]
        notes.append("levels: " + self.show_levels(reading))
        for k, (key, _, _) in zip(on, combo):
            notes.append(f"vector {t.MODULES[k]}: " + _show(low.directions, key[1]))
        notes.append("F: " + _show(low.directions, f))
        notes.append(f"selects {low.directions[d]}")
        if verdict is not None and verdict[0] == "power-on":
            n, decision = len(verdict[1]), verdict[2]
            notes.append(f"confirmed: from power-on, {n} reading{'s' if n != 1 else ''} "
                         f"drive{'s' if n == 1 else ''} the compiled controller here; "
                         f"it selects {decision.direction} ({decision.behavior})")
        elif verdict is not None:
            notes.append("confirmed: the compiled controller, put in this situation, selects "
                         f"{verdict[1].direction} ({verdict[1].behavior})")
        else:
            notes.append("not reproduced by the compiled controller: the reachability analysis "
                         "over-approximates, so this situation may not arise")
        return Diagnostic(ERROR, f"property fails: {_describe(case['property'])}", case["property"].span,
                          "the selected direction breaks it in a reachable situation", tuple(notes), code="E0504")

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
        self.keys = keys = [self.property_key(p) for p in props]
        self.outcomes, self.projected = {}, {}
        self.stats.represented = sum(self.domain_size(k, reduced=False) for k in range(len(self.spec.modules)))
        for k, low in enumerate(self.low.modules):
            # a module's outcomes carry the property keys only of the sensors it reads itself
            read = [key if key[0] & self.uses[k] else None for key in keys]
            for p, outs in enumerate(self.module_outcomes(k, read)):
                self.outcomes[(k, p)] = outs
                for i in range(len(props)):
                    merged = {}
                    for (q, v, key), w in outs.items():
                        merged.setdefault((q, v, key[i]), w)
                    self.projected[(i, k, p)] = list(merged.items())
        self.report_guards()
        self.options = self.module_options()
        self.candidate_lists, self.sums = {}, {}
        self.charged, self.ticks, self.looked, self.explorers, self.choices_cache, self.chains = 0, 0, 0, {}, {}, {}
        self.controller = type("Checked", (Engine,), {"TABLES": self.t})
        self.factors = self.reading_groups()
        try:
            situations = self.situations()
            for i, prop in enumerate(props):
                found = self.decide(i, prop, situations)
                if found is not None:
                    self.out.append(found)
                else:
                    self.stats.proved.append(_describe(prop))
        except _TooBig as e:
            where = props[0].span if props else self.spec.modules[0].span
            self.out.append(Diagnostic(
                WARNING, f"the exhaustive checks stopped after {MAX_STEPS:,} {e}: the reachable situations "
                         f"of {len(self.spec.modules)} modules are too many, so the spec's properties are "
                         "not verified", where,
                "the guard checks of each module above still hold; fewer modules switched on together "
                "in a mode make the search smaller", code="W0502"))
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
                (f"for example: {self.show_levels(chosen)} (the first in source order wins)",), code="W0501"))
        for (k, p), chosen in sorted(self.incomplete.items()):
            state = self.spec.modules[k].states[p]
            self.out.append(Diagnostic(
                ERROR, f"state `{state.name}` is declared complete, but on some readings no transition fires",
                state.span, "add a transition for them, or drop `complete`",
                (f"for example: {self.show_levels(chosen)}",), code="E0505"))




def _merge(*tests) -> dict:
    out: dict = {}
    for t in tests:
        for key, ops in t.items():
            out.setdefault(key, set()).update(ops)
    return out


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


def _mission(low, levels) -> dict:
    """The mission of every replay: the leg to landmark 1 (the ID `concrete_readings` gives
    every receiver), bearing 0 when the reading has a leg bearing at all."""
    aimed = any(levels.get(k) is not None for k, s in enumerate(low.sensors) if s["kind"] == "compass")
    return {"route": [0, 1], "bearings": {"0-1": 0} if aimed else {}}


def _situated(controller_class, low, case, arbiter):
    """A fresh controller forced into the counterexample's situation (mode, events pending,
    module states), its counters at 0."""
    tables = controller_class.TABLES
    controller = controller_class(_mission(low, case["levels"]), arbiter)
    before = case["before"]
    controller.mode = before["mode"]
    controller.pending = before["pending"]
    controller.states = list(before["states"])
    controller.counters = [[0] * len(tables.TRANSITIONS[k][s]) for k, s in enumerate(controller.states)]
    controller.mode_counters = [0] * len(tables.MODE_TRANSITIONS[controller.mode])
    return controller


def replay(tables, low, case, arbiter):
    """Put a fresh compiled controller in the counterexample's situation and step it once."""
    controller = _situated(type("Checked", (Engine,), {"TABLES": tables}), low, case, arbiter)
    return controller.step(concrete_readings(low, case["levels"]))


def _tick(controller, readings):
    """One tick: the decision, the levels the controller read, the module states after it."""
    lv, _ = controller._levels(readings)
    decision = controller.step(readings)
    return decision, lv, tuple(controller.states)


def _clone(controller):
    copy = object.__new__(type(controller))
    copy.__dict__.update(controller.__dict__)
    copy.states, copy.held, copy.strides = list(controller.states), list(controller.held), list(controller.strides)
    copy.counters = [list(c) for c in controller.counters]
    copy.mode_counters = list(controller.mode_counters)
    return copy


class _Runs:
    """Runs of the compiled controller from power-on, breadth first: each controller state met
    is stepped with every reading `tick_choices` offers for it. Controller states are told
    apart by what can change a later tick (mode, events pending, module states, counters and
    the ticks held, cut at the largest N they are compared with, the leg); the strides
    change only the command. The runs go on across calls, one tick at a time, as far as the
    verifier's `ticks` allow; a run whose mission is complete is dropped, since it selects nothing.
    """

    def __init__(self, verifier, mission):
        self.v = verifier
        t = verifier.t
        root = verifier.controller(mission, verifier.arbiter)
        self.held_cap = [[max((after for _, _, after in emits), default=0) for emits in per] for per in t.EMITS]
        self.nodes, self.parents, self.readings = [root], [None], [None]
        self.seen = {self.key(root)}
        self.index = {}         # modules → [controller states indexed so far, {their states: [controller state]}]
        self.steps = self.children()
        self.done = False

    def key(self, c):
        t = self.v.t
        return (c.mode, c.pending, tuple(c.states),
                tuple(min(h, self.held_cap[k][s]) for k, (h, s) in enumerate(zip(c.held, c.states))),
                tuple(tuple(min(n, ticks) for n, (_, _, ticks) in zip(c.counters[k], t.TRANSITIONS[k][s]))
                      for k, s in enumerate(c.states)),
                tuple(min(n, tr[3]) for n, tr in zip(c.mode_counters, t.MODE_TRANSITIONS[c.mode])),
                c.leg, c.complete)

    def children(self):
        n = 0
        while n < len(self.nodes):
            for chosen in self.v.tick_choices(tuple(self.nodes[n].states)):
                yield n, chosen
            n += 1

    def step(self):
        """Run one more tick of the breadth-first search."""
        try:
            n, chosen = next(self.steps)
        except StopIteration:
            self.done = True
            return
        child = _clone(self.nodes[n])
        child.step(concrete_readings(self.v.low, chosen))
        self.v.ticks -= 1
        self.v.stats.ticks += 1
        key = self.key(child)
        if child.complete or key in self.seen:
            return
        self.seen.add(key)
        self.nodes.append(child)
        self.parents.append(n)
        self.readings.append(chosen)

    def reach(self, modules, states):
        """The runs' controller states in which these modules are in these states, fewest ticks
        from power-on first, running more as needed."""
        index = self.index.setdefault(modules, [0, {}])
        i = 0
        while True:
            by = index[1]
            for n in range(index[0], len(self.nodes)):
                by.setdefault(tuple(self.nodes[n].states[k] for k in modules), []).append(n)
            index[0] = len(self.nodes)
            found = by.get(states, ())
            while i < len(found):
                i += 1
                yield found[i - 1]
            if self.done or self.v.ticks <= 0:
                return
            self.step()

    def trace(self, n) -> list[dict]:
        """The concrete readings that drive the controller from power-on to controller state n."""
        out = []
        while self.parents[n] is not None:
            out.append(concrete_readings(self.v.low, self.readings[n]))
            n = self.parents[n]
        return out[::-1]


MAX_READINGS = 2_000_000     # per module, tried: beyond this the exhaustive checks would take minutes


def verify(spec: m.Spec, arbiter: str | None = None, low=None) -> tuple[list[Diagnostic], Stats]:
    """Exhaustive guard checks and the spec's properties; see the module docstring. `low`: the
    spec lowered already (`lower(spec)`), if the caller has it."""
    v = _Verifier(spec, low)
    for k, mod in enumerate(spec.modules):
        n = v.domain_size(k)
        if n > MAX_READINGS:
            return [Diagnostic(WARNING, f"module `{mod.name}` meets {v.domain_size(k, reduced=False):,} combinations of "
                                        f"state and sensor levels ({n:,} to try): too many to check "
                                        "exhaustively, so its guards and the spec's properties are not verified",
                               mod.span, "fewer elements or levels per sensor, or guards that compare "
                               f"fewer levels, bring it under {MAX_READINGS:,}", code="W0502")], Stats()
    return v.run(arbiter), v.stats
