"""Semantic checks: names resolve, types and ranges hold, vectors and the table are complete.

Every check appends to one list, so a file's errors all come out in one run.
Each message names the element and points at the text that is wrong.
"""

from __future__ import annotations

import dataclasses

from .. import model as m
from ..diagnostics import ERROR, WARNING, Diagnostic, did_you_mean, listing

STOP = "Stop"          # the fail-safe command, built in
MAX_ELEMENTS = 64      # more sensor elements than any robot has: a typo, not a robot
MAX_STRIDE_LEVELS = 100
LEVELED = ("distance", "landmark")


class _Checker:
    def __init__(self, spec: m.Spec):
        self.spec = spec
        self.out: list[Diagnostic] = []
        self.dirs = spec.direction_names
        self.lo, self.hi = -10, 10
        self.misspelt: frozenset[str] = frozenset()    # unknown sensors the current module uses

    # ------------------------------------------------------------ helpers
    def error(self, code, message, span, hint=None):
        self.out.append(Diagnostic(ERROR, message, span, hint, code=code))

    def warn(self, code, message, span, hint=None):
        self.out.append(Diagnostic(WARNING, message, span, hint, code=code))

    def unused(self, message, span, hint=None):
        """A read of a sensor the module does not use; not reported while its `uses` names an
        unknown sensor: the read is likely what that misspelt name meant, reported once there."""
        if not self.misspelt:
            self.error("E0212", message, span, hint)

    def val(self, n, span=None) -> int | None:
        if isinstance(n, m.ConstRef):
            try:
                return self.spec.value(n)
            except KeyError:
                self.error("E0201", f"unknown constant `{n.name}`", n.span or span,
                           did_you_mean(n.name, [c.name for c in self.spec.consts]))
                return None
        return n

    def direction(self, name, span, what="direction"):
        if not self.dirs:          # no robot: that one error says it all
            return False
        if name not in self.dirs:
            self.error("E0202", f"unknown {what} `{name}`", span,
                       did_you_mean(name, self.dirs) or (f"the directions are {listing(self.dirs)}" if self.dirs else None))
            return False
        return True

    def potential(self, n, span):
        v = self.val(n, span)
        if v is not None and not self.lo <= v <= self.hi:
            self.error("E0301", f"potential {v} is outside the declared range {self.lo} .. {self.hi}", span)
        return v

    # ------------------------------------------------------------ entry point
    def run(self) -> list[Diagnostic]:
        self.robot()
        for s in self.spec.sensors:
            self.sensor(s)
        for g in self.spec.groups:
            s = self.select(g.select, g.span, allow_group=False)
            if g.guards is not None and s is not None:
                self.group_guards(g, s)
        for mod in self.spec.modules:
            self.module(mod)
        self.modes()
        self.arbitration()
        self.table()
        self.mission()
        self.properties()
        self.constants()
        return self.out

    def constants(self):
        """Every constant named anywhere resolves: a safety net under the checks above, which
        resolve each number where they judge it (a compass `resolution` slipped through once).
        A `tune` range holds its constant's value on its grid, so that the spec as written is
        one of the candidates `pfc tune` tries."""
        for c in self.spec.consts:
            t = c.tune
            if t is None:
                continue
            where = f"`{c.name}`'s tune range {t.lo} .. {t.hi}" + (f" step {t.step}" if t.step != 1 else "")
            if t.step < 1:
                self.error("E0215", f"{where}: the step must be at least 1", t.span)
            elif t.lo >= t.hi:
                self.error("E0215", f"{where} is empty or a single value", t.span,
                           "write the smaller end first, and leave out `tune` for a constant that must not move")
            elif (t.hi - t.lo) % t.step:
                self.error("E0215", f"{where} does not end on its grid: {t.hi} is not {t.lo} plus a multiple of {t.step}",
                           t.span, f"end it at {t.hi - (t.hi - t.lo) % t.step} or {t.hi - (t.hi - t.lo) % t.step + t.step}")
            elif c.value not in t.values():
                self.error("E0215", f"{where} does not hold its value {c.value}", t.span,
                           "the spec as written must be one of the candidates: widen the range or change the value")
        known = {c.name for c in self.spec.consts}
        reported = {(d.span.line, d.span.column, d.span.path) for d in self.out if d.span}
        stack = [self.spec]
        while stack:
            x = stack.pop()
            kind = type(x)
            if kind is m.ConstRef:
                at = x.span
                if x.name not in known and (at is None or (at.line, at.column, at.path) not in reported):
                    self.error("E0201", f"unknown constant `{x.name}`", at, did_you_mean(x.name, sorted(known)))
                    if at is not None:
                        reported.add((at.line, at.column, at.path))
            elif kind is list or kind is tuple:
                stack.extend(reversed(x))
            else:
                names = _WALKED.get(kind)
                if names is None:
                    names = _WALKED[kind] = _walked(x)
                stack.extend(getattr(x, name) for name in names)

    # ------------------------------------------------------------ robot
    def robot(self):
        r = self.spec.robot
        if r is None:
            self.error("E0401", "the spec declares no `robot`", m.Span(self.spec.path, 1, 1, 1, 2),
                       "a spec needs `robot NAME { directions { ... } ... }`")
            return
        if not r.name.isidentifier() or r.name.startswith("_"):
            self.error("E0213", f"robot name `{r.name}` cannot name a Python package", r.span)
        seen, angles = {}, {}
        for d in r.directions:
            if d.name in seen:
                self.error("E0211", f"direction `{d.name}` is declared twice", d.span)
            seen[d.name] = d
            a = self.val(d.angle, d.span)
            if a is not None:
                if not 0 <= a < 360:
                    self.error("E0301", f"direction angle {a} is outside 0 .. 359", d.span,
                               "angles are degrees counter-clockwise from the front")
                elif a in angles:
                    self.error("E0211", f"directions `{angles[a]}` and `{d.name}` have the same angle {a}", d.span)
                angles.setdefault(a, d.name)
        if len(r.directions) < 2:
            self.error("E0401", "a robot needs at least 2 directions", r.where("directions"))
        elif 0 not in angles:
            self.error("E0401", "no direction has angle 0 (the front)", r.where("directions"),
                       "selection breaks ties towards the front, so one direction must be at 0")
        if r.potential is None:
            self.error("E0401", "the robot declares no `potential` range", r.span, "e.g. `potential -10 .. 10`")
        else:
            where = r.where("potential")
            lo, hi = (self.val(x, where) for x in r.potential)
            if lo is not None and hi is not None:
                if not lo < 0 < hi:
                    self.error("E0301", f"potential range {lo} .. {hi} must include negative and positive values",
                               where, "negative values forbid a direction; the paper uses -10 .. 10")
                else:
                    self.lo, self.hi = lo, hi
        self.strides(r)
        names = set()
        for c in r.commands:
            if c.name == STOP:
                # the watchdog, a lost port and SIGTERM send it: it must stop the robot whatever
                # the spec says, so no spec may say anything about it
                self.error("E0213", "`Stop` is the built-in fail-safe command: it stands the robot still, and a spec "
                           "cannot declare it", c.span, "give your command another name; `Stop` needs no declaration")
                continue
            if c.name in names:
                self.error("E0211", f"command `{c.name}` is declared twice", c.span)
            names.add(c.name)
            if c.gait is None:
                self.error("E0401", f"command `{c.name}` has no gait", c.span,
                           "add `gait crawl forward`, `gait rotate left 30` or `gait stop`")
            elif c.gait.kind == "rotate":
                yaw = self.val(c.gait.yaw, c.gait.span)
                if yaw is not None and not 0 < yaw <= 180:
                    self.error("E0301", f"rotation of {yaw} degrees per cycle is outside 1 .. 180", c.gait.span)
            sides = set()
            for e in c.effects:
                if e.side in sides:
                    self.error("E0211", f"command `{c.name}` changes the {e.side} stride twice", e.span)
                sides.add(e.side)
                self.val(e.amount, e.span)
        self.body(r)
        if r.period is not None:
            where = r.where("period")
            p = self.val(r.period[0], where)
            if r.period[1] not in ("ms", "s"):
                self.error("E0214", f"unknown period unit `{r.period[1]}`", where, "write `ms` or `s`")
            elif p is not None and p <= 0:
                self.error("E0301", f"the control period must be positive, not {p}", where)

    def body(self, r: m.Robot):
        b = r.body
        if b is None:
            d = m.DEFAULT_BODY
            self.warn("W0401", f"the robot declares no `body`: pfc takes it to be {d.width:g} x {d.length:g} cm with "
                      "every sensor at its centre", r.span,
                      "declare it, e.g. `body { width 23, length 30, track 23, travel 0.15 }`, and say where "
                      "each sensor sits with `from (x, y) ...`: the simulator and the body check read both")
            return
        seen = set()
        for key, span in b.spans:
            if key not in m.BODY_KEYS:
                self.error("E0214", f"unknown body entry `{key}`", span,
                           did_you_mean(key, m.BODY_KEYS) or f"the body takes {', '.join(m.BODY_KEYS)}")
            elif key in seen:
                self.error("E0211", f"the body gives `{key}` twice", span)
            seen.add(key)
        missing = [k for k in m.BODY_KEYS if getattr(b, k) is None]
        if missing:
            self.error("E0401", f"the body gives no {', '.join(f'`{k}`' for k in missing)}", b.span,
                       "width and length are the footprint, track the distance between the left and right "
                       "feet, travel the cm one stride level moves its side in one period")
        for key in m.BODY_KEYS:
            v = self.val(getattr(b, key), b.where(key)) if getattr(b, key) is not None else None
            if v is not None and not 0 < v <= 1000:
                self.error("E0301", f"the body's {key} must lie in 0 .. 1000 cm, not {v:g}", b.where(key))

    def origins(self, s: m.Sensor, count: int):
        """Each element's mounting point: one per element, on the body."""
        where = s.where("origin")
        if len(s.origins) != count:
            self.error("E0304", f"sensor `{s.name}` has {count} elements but {len(s.origins)} `from` points", where)
            return
        b = self.spec.body
        try:
            half_l, half_w = self.spec.value(b.length) / 2, self.spec.value(b.width) / 2
        except (KeyError, TypeError):
            return                   # an unknown constant or a missing size: reported at the body
        for i, (x, y) in enumerate(s.origins):
            x, y = self.val(x, where), self.val(y, where)
            if x is not None and y is not None and not (abs(x) <= half_l and abs(y) <= half_w):
                self.error("E0308", f"`{s.name}[{i}]` sits at ({x:g}, {y:g}), off the {2 * half_w:g} x {2 * half_l:g} cm body",
                           where, f"x runs -{half_l:g} .. {half_l:g} (forward), y -{half_w:g} .. {half_w:g} (left)")

    def strides(self, r: m.Robot):
        if r.stride is None:
            self.error("E0401", "the robot declares no `stride` levels", r.span, "e.g. `stride 1 .. 10 start 5 5`")
            return
        where = r.where("stride")
        lo, hi = (self.val(x, where) for x in r.stride)
        start = [self.val(x, where) for x in r.stride_start]
        if lo is None or hi is None:
            return
        if not lo < hi:
            self.error("E0301", f"stride levels {lo} .. {hi} are empty", where)
            return
        if hi - lo > MAX_STRIDE_LEVELS:
            self.error("E0301", f"{hi - lo + 1} stride levels are too many (at most {MAX_STRIDE_LEVELS + 1})", where)
            return
        for side, s in zip(("left", "right"), start):
            if s is not None and not lo <= s <= hi:
                self.error("E0301", f"the start {side} stride {s} is outside {lo} .. {hi}", where)
        if not r.stride_classes:
            self.error("E0401", "the robot declares no `stride_diff` classes", r.span,
                       "Table 1 needs the 5 classes of the stride difference")
            return
        span = hi - lo
        owner: dict[int, str] = {}
        names = set()
        for c in r.stride_classes:
            if c.name in names:
                self.error("E0211", f"stride class `{c.name}` is declared twice", c.span)
            names.add(c.name)
            a = -span if c.interval.lo is None else self.val(c.interval.lo, c.span)
            b = span if c.interval.hi is None else self.val(c.interval.hi, c.span)
            if a is None or b is None:
                continue
            if a > b:
                self.error("E0406", f"stride class `{c.name}` is empty: {a} .. {b}", c.span)
                continue
            clash = None
            for d in range(max(a, -span), min(b, span) + 1):
                if d in owner:
                    clash = clash or (owner[d], d)
                else:
                    owner[d] = c.name
            if clash:
                self.error("E0406", f"stride classes `{clash[0]}` and `{c.name}` both hold the difference {clash[1]}",
                           c.span)
        missing = [d for d in range(-span, span + 1) if d not in owner]
        if missing and len(owner) > 0:
            self.error("E0406", f"no stride class holds the difference {_ranges(missing)}",
                       r.stride_classes[0].span,
                       f"left - right lies in {-span} .. {span}: the classes must cover it all")

    # ------------------------------------------------------------ sensors
    def sensor(self, s: m.Sensor):
        if s.resolution is not None:
            step = self.val(s.resolution, s.where("resolution"))
            if step is not None and not 1 <= step <= 180:
                self.error("E0301", f"a resolution of {step} degrees is outside 1 .. 180", s.where("resolution"),
                           "the RDCM-802 compass reads 8 sectors: `resolution 45`")
        count = self.val(s.count, s.span) if s.count is not None else None
        if s.kind == "compass":
            if s.count is not None or s.mounts or s.guards or s.levels or s.origins:
                self.error("E0303", f"compass `{s.name}` takes no count, `at`, `from`, `guards` or `levels`", s.span,
                           "a compass gives one bearing in degrees")
            return
        if count is None:
            if s.count is None:
                self.error("E0401", f"{s.kind} sensor `{s.name}` needs an element count", s.span,
                           f"e.g. `sensor {s.name}: {s.kind}[8]`")
            return
        if not 1 <= count <= MAX_ELEMENTS:
            self.error("E0301", f"sensor `{s.name}` has {count} elements; 1 .. {MAX_ELEMENTS} are allowed", s.span)
            return
        if len(s.mounts) != count:
            self.error("E0304", f"sensor `{s.name}` has {count} elements but {len(s.mounts)} `at` angles", s.where("mount"))
        for a in s.mounts:
            v = self.val(a, s.where("mount"))
            if v is not None and not -360 < v < 360:
                self.error("E0301", f"mounting angle {v} of `{s.name}` is outside -359 .. 359", s.where("mount"))
        if s.origins:
            self.origins(s, count)
        if len(s.guards) != count:
            self.error("E0304", f"sensor `{s.name}` has {count} elements but {len(s.guards)} guarded directions",
                       s.guards_span or s.span)
        for i, names in enumerate(s.guards):
            for g in names:
                self.direction(g, s.guards_span or s.span)
            if len(set(names)) < len(names):
                self.error("E0211", f"`{s.name}[{i}]` guards `{'+'.join(names)}`: a direction twice", s.guards_span or s.span)
            elif len(names) > 1 and s.kind == "landmark":
                self.error("E0303", f"receiver `{s.name}[{i}]` guards {'+'.join(names)}: a receiver names one direction, "
                           "the one its landmark lies in", s.guards_span or s.span)
        if s.kind == "landmark":
            if s.levels:
                self.error("E0303", f"landmark receivers have fixed levels {', '.join(m.LANDMARK_LEVELS)}",
                           s.levels[0].span)
            return
        if len(s.levels) < 2:
            self.error("E0307", f"distance sensor `{s.name}` needs at least 2 levels", s.where("levels"),
                       "e.g. `levels { danger < 15, near < 30, mid < 50, far }`")
            return
        last = None
        names = set()
        for i, lv in enumerate(s.levels):
            if lv.name in names:
                self.error("E0211", f"level `{lv.name}` is declared twice", lv.span)
            names.add(lv.name)
            if i == len(s.levels) - 1:
                if lv.below is not None:
                    self.error("E0307", f"the last level `{lv.name}` takes no threshold: it is everything beyond",
                               lv.span, f"write `{lv.name}` alone")
                continue
            if lv.below is None:
                self.error("E0307", f"level `{lv.name}` needs a threshold (`{lv.name} < N`)", lv.span,
                           "only the last level is open-ended")
                continue
            t = self.val(lv.below, lv.span)
            if t is not None and last is not None and t <= last:
                self.error("E0307", f"level thresholds must increase: {t} after {last}", lv.span)
            last = t if t is not None else last
        if s.range is not None:
            a, b = (self.val(x, s.where("range")) for x in s.range)
            if a is not None and b is not None and not 0 <= a < b:
                self.error("E0301", f"sensor range {a} .. {b} is empty or negative", s.where("range"))

    def group_guards(self, g: m.Group, s: m.Sensor):
        where = g.guards_span or g.span
        if s.kind != "distance":
            self.error("E0303", f"group `{g.name}` gives guarded directions, but `{s.name}` is not a distance sensor", where,
                       "a landmark receiver names the one direction its landmark lies in")
            return
        n = len(self.spec.elements(g.select))
        if len(g.guards) != n:
            self.error("E0304", f"group `{g.name}` selects {n} elements but gives {len(g.guards)} guarded directions", where)
        for names in g.guards:
            for d in names:
                self.direction(d, where)
            if len(set(names)) < len(names):
                self.error("E0211", f"group `{g.name}` guards `{'+'.join(names)}`: a direction twice", where)

    # ------------------------------------------------------------ selections and guards
    def resolve(self, sel: m.Select) -> m.Sensor | None:
        return self.spec.resolve(sel)

    def elements(self, sel: m.Select) -> list[int]:
        n = self.spec.element_count(self.spec.resolve(sel))
        return list(self.spec.elements(sel)) if n is not None and n <= MAX_ELEMENTS else []

    def select(self, sel: m.Select, span, allow_group=True, uses=None) -> m.Sensor | None:
        g = self.spec.group(sel.name)
        if g is not None and not allow_group:
            self.error("E0309", f"`{sel.name}` is a group; a group selects from a sensor", sel.span)
            return None
        s = self.resolve(sel)
        if s is None and g is not None:
            return None              # the group itself is wrong, and was reported at the group
        if s is None and sel.name in self.misspelt:
            return None              # reported at the module's `uses`
        if s is None:
            names = [x.name for x in self.spec.sensors] + ([x.name for x in self.spec.groups] if allow_group else [])
            self.error("E0203", f"unknown sensor or group `{sel.name}`", sel.span, did_you_mean(sel.name, names))
            return None
        if uses is not None and s.name not in uses:
            self.unused(f"`{sel.name}` reads sensor `{s.name}`, which this module does not use",
                       sel.span, f"add it to `uses`, or read only {', '.join(uses)}")
        # a group's own slice was checked at the group; here only this use's index
        if sel.lo is not None:
            if s.kind == "compass":
                self.error("E0303", f"compass `{s.name}` has no elements to index", sel.span)
                return s
            size = len(self.elements(m.Select(sel.name)))
            lo = self.val(sel.lo, sel.span)
            hi = self.val(sel.hi, sel.span) if sel.hi is not None else lo
            if lo is not None and hi is not None and size and not 0 <= lo <= hi < size:
                what = f"[{lo}]" if sel.hi is None else f"[{lo}..{hi}]"
                self.error("E0302", f"index {what} is out of range: `{sel.name}` has elements 0 .. {size - 1}",
                           sel.span)
        return s

    def level(self, sel: m.Select, level: str, span, uses=None) -> m.Sensor | None:
        s = self.select(sel, span, uses=uses)
        if s is None:
            return None
        if s.kind not in LEVELED:
            self.error("E0303", f"`{s.name}` is a {s.kind}: it has no levels to compare", span,
                       "compare distance sensors and landmark receivers; a compass feeds `bearing()`")
            return None
        names = [x.name for x in s.levels] if s.kind == "distance" else list(m.LANDMARK_LEVELS)
        if level not in names:
            self.error("E0210", f"unknown level `{level}` of {s.kind} sensor `{s.name}`", span,
                       did_you_mean(level, names) or f"its levels are {listing(names)}")
        return s

    def guard(self, g: m.Guard, uses=None, in_module=False):
        if isinstance(g, (m.And, m.Or)):
            for x in g.operands:
                self.guard(x, uses, in_module)
        elif isinstance(g, m.Not):
            self.guard(g.operand, uses, in_module)
        elif isinstance(g, m.Compare):
            s = self.level(g.select, g.level, g.span, uses)
            if s is not None and len(self.elements(g.select)) > 1:   # 0: a bad index, reported
                self.error("E0305", f"`{g.select.name}` has {len(self.elements(g.select))} elements: "
                           "compare one element, or say `any`, `all` or `no`", g.span,
                           f"e.g. `any {g.select.name} {g.op} {g.level}`")
        elif isinstance(g, m.Quantified):
            self.level(g.select, g.level, g.span, uses)
        elif isinstance(g, m.Counted):
            s = self.level(g.select, g.level, g.span, uses)
            n = self.val(g.count, g.span)
            size = len(self.elements(g.select)) if s else None
            if n is not None and size and not 0 <= n <= size:
                self.error("E0302", f"count {n} can never be reached: `{g.select.name}` has {size} elements", g.span)
        elif isinstance(g, m.BearingIs):
            s = self.spec.sensor(g.sensor)
            mission = self.spec.mission
            if s is None and g.sensor in self.misspelt:
                pass                 # reported at the module's `uses`
            elif s is None:
                self.error("E0203", f"unknown sensor `{g.sensor}` in bearing()", g.span,
                           did_you_mean(g.sensor, [x.name for x in self.spec.sensors]))
            elif s.kind == "distance" or (s.kind == "compass" and (mission is None or mission.compass != s.name)):
                self.error("E0303", f"bearing({s.name}) in a guard is the landmark's direction or the mission leg's: it needs "
                           "landmark receivers or the mission's compass", g.span,
                           "a guard can test `bearing(ir)` for receivers, or `bearing(C)` for the compass the "
                           "`mission` names")
            elif uses is not None and s.name not in uses:
                self.unused(f"`bearing({s.name})` reads a sensor this module does not use", g.span,
                           f"add it to `uses`, or read only {', '.join(uses)}")
            if g.op not in ("==", "!="):
                self.error("E0306", f"a bearing is a direction: compare it with `==` or `!=`, not `{g.op}`", g.span)
            self.direction(g.direction, g.span)
        elif isinstance(g, m.InState):
            if in_module:
                self.error("E0407", "a module's guards read its own sensors, not other modules' states", g.span,
                           "modules are independent; test module states in modes or the arbiter")
                return
            mod = self.spec.module(g.module)
            if mod is None:
                self.error("E0204", f"unknown module `{g.module}`", g.span,
                           did_you_mean(g.module, [x.name for x in self.spec.modules]))
            elif mod.state(g.state) is None:
                self.error("E0205", f"module `{mod.name}` has no state `{g.state}`", g.span,
                           did_you_mean(g.state, [s.name for s in mod.states]))

    # ------------------------------------------------------------ modules
    def entries(self, entries, mod: m.Module, where: str, need_complete: bool, span):
        given, has_default, has_peak = set(), False, False
        for e in entries:
            if isinstance(e, m.DirValue) and e.guard is not None:
                # a conditional entry adds to the vector: it neither sets nor completes a direction
                self.direction(e.direction, e.span)
                self.potential(e.value, e.span)
                self.guard(e.guard, mod.uses, in_module=True)
            elif isinstance(e, m.DirValue):
                if self.direction(e.direction, e.span):
                    if e.direction in given:
                        self.error("E0211", f"direction `{e.direction}` is given twice in {where}", e.span)
                    given.add(e.direction)
                self.potential(e.value, e.span)
            elif isinstance(e, m.Default):
                if has_default:
                    self.error("E0211", f"{where} has two `else` values", e.span)
                has_default = True
                self.potential(e.value, e.span)
            elif isinstance(e, m.Peak):
                has_peak = True
                s = self.spec.sensor(e.sensor)
                if s is None and e.sensor in self.misspelt:
                    pass             # reported at the module's `uses`
                elif s is None:
                    self.error("E0203", f"unknown sensor `{e.sensor}` in bearing()", e.span,
                               did_you_mean(e.sensor, [x.name for x in self.spec.sensors]))
                elif s.kind == "distance":
                    self.error("E0303", f"`{s.name}` is a distance sensor: bearing() needs a compass or landmark receivers",
                               e.span)
                elif s.name not in mod.uses:
                    self.unused(f"bearing({s.name}) reads a sensor module `{mod.name}` does not use", e.span)
                elif s.kind == "compass" and self.spec.mission is None:
                    self.error("E0401", f"bearing({s.name}) points along the mission's leg, but the spec has no `mission`",
                               e.span, "add `mission { landmarks ..., compass ..., advance on ... }`")
                self.potential(e.value, e.span)
            elif isinstance(e, m.Within):
                if not has_peak:
                    self.error("E0407", "`within` needs a `peak at` before it", e.span)
                d = self.val(e.degrees, e.span)
                if d is not None and not 0 < d <= 180:
                    self.error("E0301", f"`within {d}` is outside 1 .. 180 degrees", e.span)
                self.potential(e.value, e.span)
            elif isinstance(e, m.Each):
                s = self.level(e.select, e.level, e.span, mod.uses)
                if s is not None and not s.guards:
                    self.error("E0303", f"`{s.name}` guards no directions", e.span)
                self.potential(e.value, e.span)
        if need_complete and not has_default:
            missing = [d for d in self.dirs if d not in given]
            if missing:
                self.error("E0404", f"{where} gives no value for {', '.join(missing)}", span,
                           "give each direction a value, or add `else N`")

    def module(self, mod: m.Module):
        self.misspelt = frozenset(u for u in mod.uses if self.spec.sensor(u) is None)
        self.module_body(mod)
        self.misspelt = frozenset()

    def module_body(self, mod: m.Module):
        for i, u in enumerate(mod.uses):
            if u in self.misspelt:
                where = mod.uses_spans[i] if i < len(mod.uses_spans) else mod.span
                self.error("E0203", f"module `{mod.name}` uses unknown sensor `{u}`", where,
                           did_you_mean(u, [s.name for s in self.spec.sensors]))
        if mod.always:
            self.entries(mod.always, mod, f"the `always` rules of `{mod.name}`", False, mod.span)
            for e in mod.always:
                if isinstance(e, (m.Default, m.Peak, m.Within)):
                    self.error("E0407", "`always` takes direction values and `each` rules only", e.span)
        names: dict[str, m.State] = {}
        for s in mod.states:
            if s.name in names:
                self.error("E0211", f"state `{s.name}` is declared twice in module `{mod.name}`", s.span)
            names[s.name] = s
        initial = [s for s in mod.states if s.initial]
        if not initial:
            self.error("E0402", f"module `{mod.name}` has no initial state", mod.span,
                       f"mark one: `state {mod.states[0].name} initial {{`" if mod.states else None)
        for extra in initial[1:]:
            self.error("E0403", f"module `{mod.name}` has a second initial state `{extra.name}`", extra.span,
                       f"`{initial[0].name}` is already initial")
        state_names = list(names)
        for s in mod.states:
            where = f"module `{mod.name}`" if mod.stateless else f"state `{s.name}`"
            self.entries(s.entries, mod, where, True, s.span)
            for t in s.transitions:
                if t.target not in names:
                    self.error("E0205", f"module `{mod.name}` has no state `{t.target}`", t.target_span or t.span,
                               did_you_mean(t.target, state_names))
                if t.event is not None:
                    self.error("E0407", "a module's transitions take `when`, not `on EVENT`", t.span,
                               "events switch event modes")
                self.transition_numbers(t)
                if t.guard is not None:
                    self.guard(t.guard, mod.uses, in_module=True)
            for e in s.emits:
                if e.payload is not None:
                    p = self.spec.sensor(e.payload)
                    if p is None and e.payload in self.misspelt:
                        pass         # reported at the module's `uses`
                    elif p is None or p.kind != "landmark":
                        self.error("E0203" if p is None else "E0303", f"`id({e.payload})` needs landmark receivers", e.span,
                                   did_you_mean(e.payload, [x.name for x in self.spec.sensors if x.kind == "landmark"]))
                    elif p.name not in mod.uses:
                        self.unused(f"`id({p.name})` reads a sensor module `{mod.name}` does not use", e.span)
                if e.after is not None:
                    a = self.val(e.after, e.span)
                    if a is not None and a < 1:
                        self.error("E0301", f"`after {a} ticks` must be at least 1", e.span)
        for a in mod.asserts:
            src = names.get(a.state)
            if src is None:
                self.error("E0205", f"module `{mod.name}` has no state `{a.state}`", a.span,
                           did_you_mean(a.state, state_names))
                continue
            for t in a.targets:
                if t not in names:
                    self.error("E0205", f"module `{mod.name}` has no state `{t}`", a.span, did_you_mean(t, state_names))
            for t in src.transitions:
                if t.target in names and t.target not in a.targets and t.target != a.state:
                    self.error("E0503", f"state `{a.state}` goes to `{t.target}`, but the module asserts "
                               f"`{a.state}` only -> {', '.join(a.targets)}", t.target_span or t.span)

    def transition_numbers(self, t: m.Transition):
        if t.ticks is not None:
            n = self.val(t.ticks, t.span)
            if n is not None and n < 1:
                self.error("E0301", f"`for {n} ticks` must be at least 1", t.span)
        if t.priority is not None:
            p = self.val(t.priority, t.span)
            if p is not None and p < 0:
                self.error("E0301", f"priority {p} must not be negative", t.span)

    # ------------------------------------------------------------ modes
    def emitted(self) -> dict[str, m.Emit]:
        found = {}
        for mod in self.spec.modules:
            for s in mod.states:
                for e in s.emits:
                    found.setdefault(e.event, e)
        return found

    def modes(self):
        modes = self.spec.modes
        module_names = [x.name for x in self.spec.modules]
        if not modes:
            return
        names: dict[str, m.Mode] = {}
        for md in modes:
            if md.name in names:
                self.error("E0211", f"mode `{md.name}` is declared twice", md.span)
            names[md.name] = md
        initial = [md for md in modes if md.initial]
        if not initial:
            self.error("E0402", "no event mode is initial", modes[0].span,
                       f"mark one: `mode {modes[0].name} initial {{`")
        for extra in initial[1:]:
            self.error("E0403", f"a second initial mode `{extra.name}`", extra.span,
                       f"`{initial[0].name}` is already initial")
        events = self.emitted()
        consumed = set()
        switched = set()
        for md in modes:
            seen = set()
            for name in md.modules:
                if name not in module_names:
                    self.error("E0204", f"mode `{md.name}` switches on unknown module `{name}`",
                               md.modules_span or md.span, did_you_mean(name, module_names))
                elif name in seen:
                    self.error("E0211", f"mode `{md.name}` names module `{name}` twice", md.modules_span or md.span)
                seen.add(name)
                switched.add(name)
            for t in md.transitions:
                if t.target not in names:
                    self.error("E0206", f"unknown mode `{t.target}`", t.target_span or t.span,
                               did_you_mean(t.target, list(names)))
                self.transition_numbers(t)
                if t.event is not None:
                    consumed.add(t.event)
                    if t.event not in events and t.event not in m.MISSION_EVENTS:
                        known = list(events) + list(m.MISSION_EVENTS)
                        self.error("E0207", f"no module emits the event `{t.event}`", t.event_span or t.span,
                                   did_you_mean(t.event, known) or
                                   f"modules emit {', '.join(events) or 'no events'}; the mission emits leg and complete")
                if t.guard is not None:
                    self.guard(t.guard)
        for name, e in events.items():
            if name not in consumed and not (self.spec.mission and self.spec.mission.advance_on == name):
                self.warn("W0402", f"the event `{name}` is emitted but no mode or mission consumes it", e.span)
        for mod in self.spec.modules:
            if mod.name not in switched:
                self.warn("W0403", f"no event mode switches on module `{mod.name}`", mod.span)

    # ------------------------------------------------------------ arbiter, table, mission, properties
    def arbitration(self):
        a, sub = self.spec.arbiter, self.spec.subsumption
        if a is not None and a.kind == "subsumption" and sub is None:
            self.error("E0401", "`arbiter subsumption` needs a `subsumption { ... }` priority list", a.span)
        if sub is None:
            return
        module_names = [x.name for x in self.spec.modules]
        seen = set()
        for layer in sub.layers:
            if layer.module not in module_names:
                self.error("E0204", f"unknown module `{layer.module}` in the subsumption list", layer.span,
                           did_you_mean(layer.module, module_names))
            elif layer.module in seen:
                self.error("E0211", f"module `{layer.module}` is listed twice in the subsumption list", layer.span)
            seen.add(layer.module)
            if layer.guard is not None:
                self.guard(layer.guard)
        for name in module_names:
            if name not in seen:
                self.error("E0405", f"the subsumption list leaves out module `{name}`", sub.span,
                           "list every module once, highest priority first")

    def table(self):
        t = self.spec.table
        if t is None:
            self.error("E0401", "the spec has no decision `table`", m.Span(self.spec.path, 1, 1, 1, 2),
                       "Table 1 maps each direction and stride class to a command")
            return
        commands = [c.name for c in self.spec.robot.commands] if self.spec.robot else []
        placed: dict[str, m.Span] = {}

        def command(name, span):
            if name not in commands and name != "Stop":
                self.error("E0208", f"unknown command `{name}`", span, did_you_mean(name, commands))

        for r in t.rows:
            command(r.command, r.span)
            if r.direction is not None and self.direction(r.direction, r.span):
                if r.direction in placed:
                    self.error("E0211", f"direction `{r.direction}` appears twice in the table", r.span)
                placed[r.direction] = r.span
        for f in t.fixed:
            command(f.command, f.span)
            if self.direction(f.direction, f.span):
                if f.direction in placed:
                    self.error("E0211", f"direction `{f.direction}` appears twice in the table", f.span)
                placed[f.direction] = f.span
        missing = [d for d in self.dirs if d not in placed]
        if missing:
            self.error("E0405", f"the table maps no command for {', '.join(missing)}", t.span,
                       "give each direction a row, or a `fixed` mapping")
        classes = [c.name for c in self.spec.robot.stride_classes] if self.spec.robot else []
        shifted = set()
        for s in t.shifts:
            if s.stride_class not in classes:
                self.error("E0209", f"unknown stride class `{s.stride_class}`", s.span, did_you_mean(s.stride_class, classes))
            elif s.stride_class in shifted:
                self.error("E0211", f"stride class `{s.stride_class}` is shifted twice", s.span)
            shifted.add(s.stride_class)
            rows = self.val(s.rows, s.span)
            if rows is not None and abs(rows) >= max(1, len(t.rows)):
                self.error("E0301", f"a shift of {rows} rows leaves the {len(t.rows)}-row table", s.span)
        for c in classes:
            if c not in shifted:
                self.error("E0405", f"the table's `shift` says nothing for stride class `{c}`",
                           t.shifts[0].span if t.shifts else t.span, f"add `{c} 0` if it keeps the row")

    def mission(self):
        mi = self.spec.mission
        if mi is None:
            return
        spans = mi.name_spans or (mi.span,) * 3
        for name, kind, where in ((mi.landmarks, "landmark", spans[0]), (mi.compass, "compass", spans[1])):
            s = self.spec.sensor(name)
            if s is None:
                self.error("E0203", f"unknown sensor `{name}` in the mission", where,
                           did_you_mean(name, [x.name for x in self.spec.sensors]))
            elif s.kind != kind:
                self.error("E0303", f"the mission's `{name}` must be a {kind} sensor, not a {s.kind}", where)
        e = self.emitted().get(mi.advance_on)
        if e is None:
            self.error("E0207", f"the mission advances on `{mi.advance_on}`, which no module emits", spans[2],
                       did_you_mean(mi.advance_on, list(self.emitted())))
        elif e.payload is None:
            self.error("E0408", f"the event `{mi.advance_on}` carries no landmark ID to end a leg with", e.span,
                       "emit it `with id(...)`")

    def properties(self):
        for p in self.spec.properties:
            for d in p.directions:
                self.direction(d, p.span)
            if isinstance(p, m.NeverSelects) and p.each is not None:
                s = self.level(p.each.select, p.each.level, p.span)
                if s is not None and not s.guards:
                    self.error("E0303", f"`{s.name}` guards no directions", p.span)
            if isinstance(p, m.SelectsOnlyWhen):
                self.guard(p.guard)


def _ranges(values: list[int]) -> str:
    runs, start, prev = [], values[0], values[0]
    for v in values[1:] + [None]:
        if v is not None and v == prev + 1:
            prev = v
            continue
        runs.append(str(start) if start == prev else f"{start} .. {prev}")
        if v is not None:
            start = prev = v
    return ", ".join(runs)


def check(spec: m.Spec) -> list[Diagnostic]:
    return _Checker(spec).run()


_WALKED: dict[type, tuple[str, ...]] = {}     # per model class, the fields `constants` walks into


def _walked(x) -> tuple[str, ...]:
    """The fields of a model node that may hold constants, last first (the walk pops them in
    order); nothing for a value, a span, or anything else not a dataclass."""
    if not dataclasses.is_dataclass(x) or isinstance(x, m.Span) or isinstance(x, type):
        return ()
    return tuple(f.name for f in reversed(dataclasses.fields(x))
                 if f.name not in ("span", "spans", "lines") and not f.name.endswith("_span"))
