"""`pfc tune`: the spec's `tune` constants searched with optuna, every candidate proved first.

A candidate is the root file with its tunable constants set, printed by pfc's printer (comments
kept) and loaded from that text. It must pass what `pfc check --strict` demands (every
property, the body check, the graph checks, and no warning) before any run: a candidate that
does not is recorded as unsafe and never scored. A safe one runs on every search world for
every seed (tasks for `pfc.sim.batch`, local or on a Dask cluster) and is scored by
`score`. The study is optuna's, in SQLite when asked, so an interrupted tune resumes; the
sampler is reseeded from the seed and the candidate's number, so a resumed tune proposes what
an uninterrupted one would have.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
from dataclasses import dataclass

from . import model as m
from .lang.loader import Loaded, load
from .lang.printer import print_spec

STUDY_NAME = "pfc-tune"
ATTEMPTS = 10          # proposals drawn per candidate before a repeat is accepted


class TuneError(Exception):
    """Something the user must change before the tune can run (said in one line)."""


@dataclass(frozen=True)
class Knob:
    name: str
    value: int          # as the spec writes it
    lo: int
    hi: int
    step: int
    line: int | None


def knobs(loaded: Loaded) -> list[Knob]:
    """The root file's tunable constants, in source order. A `tune` in an imported file is
    refused: the tuned spec is one file, written with -o."""
    root = loaded.files[0]
    found = [Knob(c.name, c.value, c.tune.lo, c.tune.hi, c.tune.step, c.span.line if c.span else None)
             for c in root.items if isinstance(c, m.Const) and c.tune is not None]
    for f in loaded.files[1:]:
        for c in f.items:
            if isinstance(c, m.Const) and c.tune is not None:
                raise TuneError(f"{f.path}: `{c.name}` has a tune range, but only the file given to "
                                f"pfc tune is tuned: declare the constant there")
    if not found:
        raise TuneError(f"{root.path} has no tunable constant: mark one, e.g. `const VETO = -5 tune -10 .. -1`")
    return found


def candidate(loaded: Loaded, values: dict[str, int]) -> str:
    """The root file with these constants' values, as pfc's printer writes it (comments kept)."""
    root = loaded.files[0]
    items = tuple(dataclasses.replace(it, value=values[it.name])
                  if isinstance(it, m.Const) and it.name in values else it for it in root.items)
    return print_spec(dataclasses.replace(root, items=items), loaded.comments[root.path], loaded.sources[root.path])


def vet(loaded: Loaded, text: str):
    """What `pfc check --strict` would report on the candidate `text`: [] when it is safe.
    Returns (problems, the candidate loaded)."""
    from .check import check_report

    mine = load(loaded.spec.path, sources={**loaded.sources, loaded.spec.path: text})
    problems = list(mine.diagnostics)
    if mine.spec is not None and not any(d.is_error for d in problems):
        problems += check_report(mine.spec, True)[0]
    return [d for d in problems if d.is_error or d.severity == "warning"], mine


def score(runs: list[dict], limit: int) -> float:
    """The objective, larger is better: runs that reached the goal first, then fewer blocked ticks
    and collisions, then fewer ticks in all. Each criterion only breaks the previous one's ties
    (the weights exceed what the lower criteria can sum to over these runs, `limit` ticks each).
    The number is exact in a float while `exact(n, limit)`."""
    n = len(runs)
    ticks = sum(r["ticks"] for r in runs)
    bad = sum(r["blocked_ticks"] + r["collisions"] for r in runs)
    goals = sum(bool(r["reached_goal"]) for r in runs)
    tick_weight = n * limit + 1                      # > any tick total
    bad_weight = (2 * n * limit + 1) * tick_weight   # > any blocked + collisions total, weighted
    return float(goals * bad_weight - bad * tick_weight - ticks)


def exact(runs: int, limit: int) -> bool:
    """Whether `score` over `runs` runs of `limit` ticks stays below 2**53 (100 runs of 3,000
    ticks, a 5-world x 20-seed tune of 600 s at 200 ms, reach 2 * 10**13)."""
    return (runs + 1) * (2 * runs * limit + 1) * (runs * limit + 1) < 2 ** 53


def summary(runs: list[dict]) -> dict:
    """What the report shows of a set of runs."""
    n = len(runs)
    return {"runs": n,
            "success_rate": round(sum(bool(r["reached_goal"]) for r in runs) / n, 3) if n else None,
            "mean_blocked_ticks": round(sum(r["blocked_ticks"] for r in runs) / n, 2) if n else None,
            "mean_collisions": round(sum(r["collisions"] for r in runs) / n, 2) if n else None,
            "mean_time_s": round(sum(r["time_s"] for r in runs) / n, 2) if n else None}


@dataclass
class Candidate:
    number: int                          # 0: the spec as written
    values: dict[str, int]
    unsafe: list[str] | None = None      # the checks' first complaints, when it failed them
    score: float | None = None
    per_world: dict | None = None        # world name -> summary
    repeat_of: int | None = None


class Tuner:
    """One tune: the spec, the search worlds, the study. `runner` runs tasks (pfc.sim.batch)."""

    def __init__(self, loaded: Loaded, worlds, seeds: int, runner, max_time: float = 600.0,
                 seed: int = 0, study_path: str | None = None, arbiter: str | None = None):
        import optuna

        self.loaded, self.worlds, self.seeds, self.runner = loaded, list(worlds), seeds, runner
        self.max_time, self.seed, self.arbiter = max_time, seed, arbiter
        self.knobs = knobs(loaded)
        self.limit = int(max_time / (loaded.spec.period_ms / 1000))
        if not exact(len(self.worlds) * seeds, self.limit):
            raise TuneError(f"{len(self.worlds)} worlds x {seeds} seeds of up to {self.limit} ticks are more than the "
                            "objective can rank exactly: fewer seeds, or a shorter --max-time")
        self.distributions = {k.name: optuna.distributions.IntDistribution(k.lo, k.hi, step=k.step)
                              for k in self.knobs}
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        storage = f"sqlite:///{study_path}" if study_path else None
        try:
            self.study = optuna.create_study(study_name=STUDY_NAME, storage=storage, direction="maximize",
                                             load_if_exists=True)
        except Exception as e:        # sqlalchemy's errors: not a database, not writable, ...
            cause = str(getattr(e, "orig", None) or e).splitlines()[0]
            raise TuneError(f"{study_path}: cannot keep the study there: {cause}") from None
        self._own(study_path)

    def fingerprint(self) -> dict:
        """What a study is of: a resumed tune must be the same tune."""
        digest = hashlib.sha256(json.dumps(sorted(self.loaded.sources.items())).encode()).hexdigest()
        return {"spec": self.loaded.spec.path, "spec_sha256": digest,
                "knobs": [[k.name, k.lo, k.hi, k.step] for k in self.knobs],
                "worlds": [w.name for w in self.worlds], "seeds": self.seeds, "max_time": self.max_time,
                "seed": self.seed, "arbiter": self.arbiter}

    def _own(self, study_path):
        mine = self.fingerprint()
        theirs = self.study.user_attrs.get("pfc")
        if theirs is None:
            self.study.set_user_attr("pfc", mine)
        elif theirs != mine:
            differ = sorted(k for k in mine if mine[k] != theirs.get(k))
            raise TuneError(f"{study_path} holds a study of another tune (it differs in: {', '.join(differ)}); "
                            "give another --study file, or delete this one")
        from optuna.trial import TrialState
        for t in self.study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            # left running by a tune that was killed: not a result; it is proposed again
            self.study.tell(t.number, state=TrialState.FAIL)

    # ------------------------------------------------------------------ the search
    def finished(self) -> list:
        """The candidates tried so far, in order: the scored and the unsafe (a failed trial that is
        neither was interrupted, or a repeated proposal put aside)."""
        from optuna.trial import TrialState
        return [t for t in self.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.FAIL))
                if t.state == TrialState.COMPLETE or "unsafe" in t.user_attrs]

    def candidates(self) -> list[Candidate]:
        return [self._candidate(i, t) for i, t in enumerate(self.finished())]

    @staticmethod
    def _candidate(number, t) -> Candidate:
        a = t.user_attrs
        return Candidate(number, dict(t.params), a.get("unsafe"), t.value, a.get("per_world"), a.get("repeat_of"))

    def step(self, progress=None) -> Candidate:
        """Propose, vet and (when safe) score the next candidate. A proposal already tried is
        put aside and another drawn (up to ATTEMPTS times: a small space runs out of new ones,
        and then the repeat stands, with the outcome it had)."""
        import optuna
        from optuna.trial import TrialState

        done = self.finished()
        number = len(done)
        if number == 0 and not self.study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
            self.study.enqueue_trial({k.name: k.value for k in self.knobs})    # the spec as written
        for attempt in range(ATTEMPTS):
            self.study.sampler = optuna.samplers.TPESampler(seed=(self.seed * 1_000_003 + number) * ATTEMPTS + attempt)
            trial = self.study.ask(self.distributions)
            values = {k.name: trial.params[k.name] for k in self.knobs}
            earlier = next((i for i, t in enumerate(done) if t.params == values), None)
            if earlier is None or attempt == ATTEMPTS - 1:
                break
            trial.set_user_attr("discarded", True)
            self.study.tell(trial, state=TrialState.FAIL)
        try:
            if earlier is not None:                    # the same constants: the same outcome
                before = done[earlier]
                trial.set_user_attr("repeat_of", earlier)
                for key in ("unsafe", "per_world"):
                    if key in before.user_attrs:
                        trial.set_user_attr(key, before.user_attrs[key])
                if before.state == TrialState.FAIL:
                    self.study.tell(trial, state=TrialState.FAIL)
                else:
                    self.study.tell(trial, before.value)
            else:
                self._evaluate(trial, values, progress)
        except BaseException:
            # interrupted (^C) or broken: not a result; a resumed tune proposes it again
            trial.set_user_attr("interrupted", True)
            self.study.tell(trial, state=TrialState.FAIL)
            raise
        return self._candidate(number, self.study.trials[trial.number])

    def _evaluate(self, trial, values, progress):
        from optuna.trial import TrialState

        text = candidate(self.loaded, values)
        problems, mine = vet(self.loaded, text)
        if problems:
            trial.set_user_attr("unsafe", [_said(d) for d in problems[:3]] + (
                [f"... and {len(problems) - 3} more"] if len(problems) > 3 else []))
            self.study.tell(trial, state=TrialState.FAIL)
            return
        runs = self.run(text, self.worlds, progress)
        trial.set_user_attr("per_world", {name: summary(rs) for name, rs in runs.items()})
        self.study.tell(trial, score([r for rs in runs.values() for r in rs], self.limit))

    def run(self, text: str, worlds, progress=None, trail: bool = False) -> dict:
        """Every seed of the spec `text` on each world: world name -> [metrics] (with trail:
        [(metrics, trail)])."""
        from .sim.batch import tasks_of

        arbiters = (self.arbiter,)
        work = [t for w in worlds for t in tasks_of(self.loaded, w, self.seeds, arbiters, self.max_time,
                                                    trail=trail, root_text=text)]
        results = self.runner.map(work, progress)
        out: dict = {}
        for task, (metrics, track, _) in zip(work, results):
            out.setdefault(task.world.name, []).append((metrics, track) if trail else metrics)
        return out

    def best(self) -> Candidate:
        """The best safe candidate (the earliest of equals); the spec as written when none beat it."""
        found = best_of(self.candidates())
        if found is None:
            raise TuneError("no candidate passed the checks: not even the spec as written "
                            "(run `pfc check --strict` on it)")
        return found


def best_of(found: list[Candidate]) -> Candidate | None:
    """The best scored of these candidates, the earliest of equals; None when none was scored."""
    scored = [c for c in found if c.score is not None]
    if not scored:
        return None
    top = max(c.score for c in scored)
    return next(c for c in scored if c.score == top)


def _said(d) -> str:
    where = f"{d.span.line}:{d.span.column}: " if d.span else ""
    return f"{where}{d.severity}[{d.code}]: {d.message}" if d.code else f"{where}{d.severity}: {d.message}"


def diff(loaded: Loaded, before: dict, after: dict) -> str:
    """The tuned root file against the spec as written, both as the printer writes them."""
    path = loaded.spec.path
    a, b = candidate(loaded, before), candidate(loaded, after)
    return "".join(difflib.unified_diff(a.splitlines(keepends=True), b.splitlines(keepends=True),
                                        f"{path}", f"{path} (tuned)"))


# ---------------------------------------------------------------------- what a tune tells
def outcome(tuner: Tuner, holdouts, trails: bool = False) -> dict:
    """The tune's result as plain data (JSON): every candidate, and the spec as written against
    the best candidate on the search worlds and the hold-outs. `trails`: also the tracks of
    both on every world, under "tracks" (for plots; not JSON)."""
    found = tuner.candidates()
    out = {"spec": tuner.loaded.spec.path, "seeds": tuner.seeds, "max_time": tuner.max_time,
           "knobs": [dataclasses.asdict(k) for k in tuner.knobs],
           "worlds": [w.name for w in tuner.worlds], "holdouts": [w.name for w in holdouts],
           "candidates": [dataclasses.asdict(c) for c in found],
           "unsafe": sum(c.unsafe is not None for c in found)}
    if found[0].unsafe is not None:
        return out
    best = tuner.best()
    texts = {"before": candidate(tuner.loaded, found[0].values), "best": candidate(tuner.loaded, best.values)}
    runs, tracks = {}, {}
    for key, text in texts.items():
        if key == "best" and best.number == 0:
            runs[key], tracks[key] = runs["before"], tracks.get("before")
            continue
        if trails:
            tracks[key] = tuner.run(text, tuner.worlds + list(holdouts), trail=True)
            runs[key] = {name: [m for m, _ in rs] for name, rs in tracks[key].items()}
        else:
            runs[key] = tuner.run(text, holdouts)
    for key, c in (("before", found[0]), ("best", best)):
        out[key] = {"number": c.number, "values": c.values, "search": c.per_world,
                    "holdout": {w.name: summary(runs[key][w.name]) for w in holdouts}}
    if trails:
        out["tracks"] = tracks
    return out


def pooled(per_world: dict) -> dict:
    """One summary of several worlds' (weighted by their runs)."""
    n = sum(s["runs"] for s in per_world.values())
    if not n:
        return {}
    return {key: round(sum(s[key] * s["runs"] for s in per_world.values()) / n, 3)
            for key in ("success_rate", "mean_blocked_ticks", "mean_collisions", "mean_time_s")} | {"runs": n}


def report(out: dict, changes: str, console=None) -> None:
    """The tune's outcome on the terminal: before and after per world, the unsafe, the diff."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    console = console or Console()
    before, best = out["before"], out["best"]
    seeds = f"{out['seeds']} seed{'s' * (out['seeds'] != 1)}"
    title = (f"{out['spec']}: as written (#0) → the best of {len(out['candidates'])} candidates "
             f"(#{best['number']}), {seeds} per world; means per run (blocked: ticks)")
    table = Table(title=title, box=box.SIMPLE_HEAD, pad_edge=False, collapse_padding=True)
    for column in ("world", "", "success", "blocked", "collisions", "time s"):
        table.add_column(column, justify="left" if column in ("world", "") else "right", no_wrap=True)

    def cells(a, b, key, fmt):
        if a.get(key) is None:
            return "-"
        return f"{fmt.format(a[key])} → {fmt.format(b[key])}"

    def row(name, kind, a, b):
        table.add_row(name, kind, cells(a, b, "success_rate", "{:.0%}"), cells(a, b, "mean_blocked_ticks", "{:.1f}"),
                      cells(a, b, "mean_collisions", "{:.2f}"), cells(a, b, "mean_time_s", "{:.0f}"))

    for kind, key, names in (("search", "search", out["worlds"]), ("hold-out", "holdout", out["holdouts"])):
        for name in names:
            row(name, kind, before[key][name], best[key][name])
        if len(names) > 1:
            row(f"all {len(names)}", kind, pooled(before[key]), pooled(best[key]))
    console.print(table)
    unsafe = [c for c in out["candidates"] if c["unsafe"] is not None]
    console.print(f"{len(unsafe)} of {len(out['candidates'])} candidates failed the checks and were never simulated"
                  + (":" if unsafe else "."), highlight=False)
    for c in unsafe[:5]:
        values = ", ".join(f"{k} {v}" for k, v in c["values"].items())
        console.print(f"  #{c['number']} ({values}): {c['unsafe'][0]}", highlight=False, markup=False, soft_wrap=True)
    if len(unsafe) > 5:
        console.print(f"  ... and {len(unsafe) - 5} more (--json lists them all)", highlight=False)
    if best["number"] == 0:
        console.print("No candidate did better than the spec as written: it is the tuned spec.", highlight=False)
    else:
        console.print(changes, highlight=False, markup=False, end="", soft_wrap=True)


def plots(tuner: Tuner, out: dict, holdouts=()) -> dict[str, bytes]:
    """PNG files by name: the search's history, the constants' importances (when optuna can
    estimate them), and each world's tracks before and after."""
    from .sim.batch import plot_panels
    from .sim.plot import png, pyplot

    files = {}
    plt = pyplot()
    found = out["candidates"]
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    xs = [c["number"] for c in found if c["score"] is not None]
    rates = [pooled(c["per_world"])["success_rate"] for c in found if c["score"] is not None]
    ax.plot(xs, rates, "o", color="tab:blue", label="candidate (success on the search worlds)")
    best_x, best_y, top = [], [], None
    for x, c in zip(xs, [c for c in found if c["score"] is not None]):
        if top is None or c["score"] > top[0]:
            top = (c["score"], pooled(c["per_world"])["success_rate"])
        best_x.append(x)
        best_y.append(top[1])
    ax.step(best_x, best_y, where="post", color="tab:green", label="best so far (by the objective)")
    unsafe = [c["number"] for c in found if c["unsafe"] is not None]
    if unsafe:
        ax.plot(unsafe, [0] * len(unsafe), "x", color="tab:red", label="unsafe: failed the checks, not simulated")
    ax.set_xlabel("candidate (#0: the spec as written)")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"pfc tune {out['spec']}: {len(found)} candidates")
    fig.tight_layout()
    files["history.png"] = png(fig)
    importances = _importances(tuner)
    if importances:
        fig, ax = plt.subplots(figsize=(6, 1 + 0.4 * len(importances)), dpi=110)
        names = list(importances)[::-1]
        ax.barh(names, [importances[n] for n in names], color="tab:blue")
        ax.set_xlabel("importance (PED-ANOVA, optuna)")
        ax.set_title("What the objective depends on")
        fig.tight_layout()
        files["importances.png"] = png(fig)
    tracks = out.get("tracks")
    if tracks:
        for world in tuner.worlds + list(holdouts):
            panels = [("as written (#0)", tracks["before"][world.name]),
                      (f"tuned (#{out['best']['number']})", tracks["best"][world.name])]
            files[f"tracks-{world.name}.png"] = plot_panels(world, panels, f"{world.name}: {out['seeds']} seeds")
    return files


def _importances(tuner: Tuner) -> dict:
    """Each constant's importance by optuna's PED-ANOVA (no scikit-learn needed, unlike its fANOVA;
    deterministic); {} when there are too few scored candidates or a single constant."""
    import optuna
    from optuna.trial import TrialState

    if len(tuner.knobs) < 2 or len(tuner.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))) < 3:
        return {}
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # "importances will be equal": the plot shows it
        try:
            return optuna.importance.get_param_importances(
                tuner.study, evaluator=optuna.importance.PedAnovaImportanceEvaluator())
        except (RuntimeError, ValueError):
            return {}
