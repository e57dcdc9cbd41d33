"""The `pfc` command.

Exit status: 0 success, 1 an input file is invalid (diagnostics printed), 2 a usage
error (unknown option, unreadable file). Each subcommand imports what it needs
when it runs, so `pfc check` does not pay for the simulator or the code generator.
"""

from __future__ import annotations

import sys

import click

from . import __version__
from .sim.emulate import FAULTS

EXIT_INVALID = 1
EXIT_USAGE = 2


def _fail_usage(message: str):
    click.echo(f"pfc: error: {message}", err=True)
    sys.exit(EXIT_USAGE)


def _write_output(path: str, data) -> None:
    """Write an output file in one step (a device or FIFO is written to); exit 2 when it cannot be."""
    from .util import write_bytes_atomic
    try:
        write_bytes_atomic(path, data.encode("utf-8") if isinstance(data, str) else data)
    except OSError as e:
        _fail_usage(f"{path}: cannot write: {e.strerror or e}")


def _load_checked(path: str, strict: bool = False):
    """Load and check a spec; print its diagnostics. Returns (loaded, diagnostics, ok)."""
    return _checked(path, strict)[:3]


def _checked(path: str, strict: bool = False, exhaustive: bool = True):
    """As _load_checked, and what the checks established (a pfc.check.Report); without
    `exhaustive`, names, types and machines only."""
    from .check import Report, check_report
    from .diagnostics import render_all
    from .lang.loader import load

    loaded = load(path, cached=True)
    unreadable = [d for d in loaded.diagnostics if d.span is None]
    if unreadable and loaded.spec is None and not loaded.sources:
        _fail_usage(unreadable[0].message)
    diagnostics, report = list(loaded.diagnostics), Report()
    if loaded.spec is not None and not any(d.is_error for d in diagnostics):
        found, report = check_report(loaded.spec, exhaustive, loaded.sources)
        diagnostics += found
    if diagnostics:
        click.echo(render_all(diagnostics, loaded.sources), err=True)
    errors = sum(d.is_error or (strict and d.severity == "warning") for d in diagnostics)
    return loaded, diagnostics, errors == 0, report


def _count(n: int, word: str) -> str:
    """`1 mode`, `3 modes`."""
    return f"{n:,} {word}{'s' * (n != 1)}"


def _complete_files(*suffixes):
    """Shell completion of paths ending in one of `suffixes` (and of folders to look in)."""
    def complete(ctx, param, incomplete: str):
        import os

        from click.shell_completion import CompletionItem
        folder, prefix = os.path.split(incomplete)
        try:
            names = sorted(os.listdir(folder or "."))
        except OSError:
            return []
        files, folders = [], []
        for name in names:
            path = os.path.join(folder, name)
            if not name.startswith(prefix) or name.startswith(".") and not prefix.startswith("."):
                continue
            if os.path.isdir(path):
                folders.append(CompletionItem(path + os.sep))
            elif name.endswith(suffixes):
                files.append(CompletionItem(path))
        # only folders: the shell's own path completion goes into them without a space after
        return files + folders if files else [CompletionItem(incomplete, type="file")] if folders else []
    return complete


def _complete_modules(ctx, param, incomplete: str):
    """Shell completion of `--module`: the modules of the spec already on the command line."""
    from click.shell_completion import CompletionItem

    from .lang.loader import load
    # with the option's value still to come, click leaves the arguments unparsed, in ctx.args
    spec = ctx.params.get("spec") or next((a for a in ctx.args if a.endswith(".pf")), None)
    loaded = load(spec) if spec else None
    if loaded is None or loaded.spec is None:
        return []
    names = [x.name for x in loaded.spec.modules] + (["modes"] if loaded.spec.modes else [])
    return [CompletionItem(n) for n in names if n.startswith(incomplete)]


SPEC_FILE = dict(type=click.Path(dir_okay=False), shell_complete=_complete_files(".pf"))
YAML_FILE = dict(type=click.Path(dir_okay=False), shell_complete=_complete_files(".yaml", ".yml"))


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "-V", "--version", prog_name="pfc")
def main():
    """Write, check, simulate and deploy Potential Function robot controllers."""


@main.command()
@click.argument("specs", nargs=-1, required=True, **SPEC_FILE)
@click.option("--strict", is_flag=True, help="Treat warnings as errors.")
@click.option("-q", "--quiet", is_flag=True, help="One line per valid file, not what was proved.")
def check(specs, strict, quiet):
    """Check specs: diagnostics, or what was proved.

    Prints each error and warning with its place; for a valid file, what the checks proved:
    the machines sound, the guards, the properties over every reachable situation, the body.

    \b
      pfc check specs/quadruped.pf
      pfc check --strict -q specs/*.pf
    """
    worst = 0
    for path in specs:
        loaded, diagnostics, ok, report = _checked(path, strict)
        if not ok:
            errors = sum(d.is_error for d in diagnostics)
            click.echo(f"{path}: {_count(errors, 'error')}, {_count(len(diagnostics) - errors, 'warning')}", err=True)
            worst = EXIT_INVALID
            continue
        spec = loaded.spec
        states = sum(len(x.states) for x in spec.modules)
        transitions = sum(len(s.transitions) for x in spec.modules for s in x.states)
        warnings = f", {_count(len(diagnostics), 'warning')}" if diagnostics else ""
        click.echo(f"{path}: ok: {_count(len(spec.modules), 'module')}, {_count(states, 'state')}, "
                   f"{_count(transitions, 'transition')}, {_count(len(spec.modes), 'mode')}{warnings}")
        if not quiet:
            click.echo(_proved(report))
    sys.exit(worst)


def _proved(r) -> str:
    """What a clean check established, one fact a line."""
    lines = [f"  sound: every state of {_count(r.machines, 'machine')} reachable, none a trap"]
    lines += [f"  held: {a}" for a in r.asserts]
    if r.exhaustive:
        if r.exclusive:
            lines.append(f"  guards: no two transitions of one priority both hold, in "
                         f"{_count(r.situations, 'situation')} (each state with each sensor level)")
        how = " (module by module)" if r.per_module else ""
        lines.append(f"  proved over {_count(r.configurations, 'reachable configuration')}{how}:"
                     if r.properties else "  no properties declared (`assert never selects ...`)")
        lines += [f"    {p}" for p in r.properties]
    else:
        lines.append("  guards and properties: not verified (see the warning)")
    if r.body:
        lines.append("  body: every direction's path is seen by an element that forbids it")
    return "\n".join(lines)


@main.command()
@click.argument("spec", **SPEC_FILE)
@click.argument("scenarios", nargs=-1, **YAML_FILE)
@click.option("-k", "select", metavar="SUBSTRING", help="Run only the scenarios whose name contains this (any case).")
@click.option("--coverage", "coverage_path", type=click.Path(dir_okay=False),
              help="Save the scenarios' coverage here (JSON) for `pfc coverage --from`.")
def test(spec, scenarios, select, coverage_path):
    """Run scenarios on SPEC's compiled controller.

    Each scenario feeds the compiled package (the code that is deployed) readings and checks
    the decisions, or runs a world headless and checks its metrics (docs/scenarios.md). With
    no SCENARIOS, the files beside the spec by convention: scenarios/STEM.yaml, then
    scenarios/STEM.*.yaml (for specs/quadruped.pf: specs/scenarios/quadruped.yaml and
    quadruped.runs.yaml). Exit 0 when all pass, 1 when one fails or a file is invalid.

    \b
      pfc test specs/quadruped.pf
      pfc test specs/quadruped.pf specs/scenarios/quadruped.yaml -k urgent
    """
    from .scenario import default_paths, load_suite, run_suite
    from .sim.engine import compiled_controller
    from .yamlfile import YamlError

    # names, types and machines, not the exhaustive proofs: `pfc check` is for those
    loaded, _, ok, _ = _checked(spec, exhaustive=False)
    if not ok:
        sys.exit(EXIT_INVALID)
    paths = list(scenarios) or default_paths(spec)
    if not paths:
        _fail_usage(f"no scenario files given, and none beside {spec} (scenarios/STEM.yaml, scenarios/STEM.*.yaml)")
    package = compiled_controller(loaded.spec, loaded.sources)
    suites, invalid = [], 0
    for path in paths:
        try:
            suites.append(load_suite(path, package.tables))
        except YamlError as e:
            _print_yaml(path, e.diagnostics)
            invalid += 1
    if select is not None and suites and not any(select.lower() in s.name.lower()
                                                 for suite in suites for s in suite.scenarios):
        _fail_usage(f"no scenario's name contains `{select}`")
    passed = failed = 0
    recorder = None
    if coverage_path:
        from .coverage import Recorder
        recorder = Recorder()
    for suite in suites:
        for result in run_suite(package, suite, recorder, select):
            click.echo(result.report())
            passed, failed = passed + result.passed, failed + (not result.passed)
    if recorder is not None and recorder.data is not None:
        import json
        _write_output(coverage_path, json.dumps(recorder.data, sort_keys=True) + "\n")
    invalid_files = f", {_count(invalid, 'invalid file')}" if invalid else ""
    click.echo(f"{passed} passed, {failed} failed{invalid_files}")
    sys.exit(EXIT_INVALID if failed or invalid else 0)


@main.command()
@click.argument("files", nargs=-1, required=True, **SPEC_FILE)
@click.option("--check", "check_only", is_flag=True,
              help="Change nothing; exit 1 if a file is not in canonical form.")
def fmt(files, check_only):
    """Format spec files canonically.

    Rewrites FILES in canonical form, comments kept; with --check, changes nothing, shows what
    would change (a unified diff on stdout) and exits 1 if anything would.

    \b
      pfc fmt specs/*.pf
      pfc fmt --check specs/quadruped.pf | less
    """
    from .diagnostics import read_text, render_all
    from .lang.parser import normalise, parse_text
    from .lang.printer import print_spec

    status = 0
    for path in files:
        text, problem = read_text(path, "spec")
        if problem is not None:
            if problem.span is None:
                _fail_usage(problem.message)
            click.echo(render_all([problem], {}), err=True)
            status = EXIT_INVALID
            continue
        spec_file, diagnostics, comments = parse_text(text, path)
        if spec_file is None:
            click.echo(render_all(diagnostics, {path: text}), err=True)
            status = EXIT_INVALID
            continue
        canonical = print_spec(spec_file, comments, normalise(text))
        if canonical == text:
            continue
        if check_only:
            import difflib
            diff = difflib.unified_diff(text.splitlines(keepends=True), canonical.splitlines(keepends=True),
                                        f"{path}", f"{path} (pfc fmt)")
            click.echo("".join(line if line.endswith("\n") else line + "\n" for line in diff), nl=False)
            click.echo(f"{path}: not in canonical form (run `pfc fmt {path}`)", err=True)
            status = EXIT_INVALID
        else:
            _write_output(path, canonical)
            click.echo(f"formatted {path}")
    sys.exit(status)


@main.command()
@click.argument("name")
@click.option("--robot", type=click.Choice(["quadruped", "wheeled", "hexapod"]), default="quadruped",
              show_default=True, help="The bundled robot to start from.")
@click.option("--dir", "parent", type=click.Path(file_okay=False), default=".", show_default=True,
              help="Make the project's folder here.")
def init(name, robot, parent):
    """Start a project: a spec, a world, a profile.

    Makes the folder NAME with NAME.pf (a bundled robot's spec, renamed), world.yaml (a mission
    of two legs) and hardware.yaml (a profile for the spec's sensors), which check clean and
    simulate as they are.

    \b
      pfc init mybot --robot wheeled
      cd mybot && pfc check mybot.pf && pfc sim mybot.pf --world world.yaml
    """
    import os

    from .init import project_files, write_project

    if not name.isidentifier():
        _fail_usage(f"`{name}` cannot name a robot: use letters, digits and _, not starting with a digit")
    folder = os.path.join(parent, name)
    if os.path.lexists(folder):
        _fail_usage(f"{folder} already exists: choose another NAME or --dir; nothing was written")
    files = project_files(name, robot)
    try:
        write_project(folder, files)
    except OSError as e:
        _fail_usage(f"{folder}: cannot write: {e.strerror or e}; nothing was written")
    for relative in sorted(files):
        click.echo(f"wrote {os.path.join(folder, relative)}")
    click.echo(f"next: pfc check {os.path.join(folder, name + '.pf')}")


@main.command("compile")
@click.argument("spec", **SPEC_FILE)
@click.option("-o", "--output", required=True, type=click.Path(file_okay=False),
              help="The package folder to write (its name is the import name).")
@click.option("--strict", is_flag=True, help="Treat warnings as errors.")
def compile_(spec, output, strict):
    """Compile SPEC into a controller package.

    Checks SPEC first (a spec with errors is not compiled, and OUTPUT is left as it was), then
    writes a standalone Python package: the controller, its serial drivers and a run loop.

    \b
      pfc compile specs/quadruped.pf -o generated/quadruped
      python -m quadruped --hardware hw.json     # in generated/, on the robot
    """
    import os

    from .codegen import CompileError, package_name_problem, render, write_package

    package = os.path.basename(os.path.normpath(output))
    if package_name_problem(package):
        _fail_usage(package_name_problem(package))
    loaded, diagnostics, ok = _load_checked(spec, strict)
    if not ok:
        click.echo(f"{spec}: not compiled; {output} is unchanged", err=True)
        sys.exit(EXIT_INVALID)
    warnings = sum(not d.is_error for d in diagnostics)
    checks = {"errors": 0, "warnings": warnings, "clean": warnings == 0}     # what a hot reload asks for
    try:
        write_package(render(loaded.spec, loaded.sources, package, checks), output)
    except (CompileError, OSError) as e:
        click.echo(f"pfc: error: {e}; {output} is unchanged", err=True)
        sys.exit(EXIT_INVALID)
    click.echo(f"compiled {spec} -> {output}")


@main.command()
@click.argument("spec", **SPEC_FILE)
@click.option("--module", "only", metavar="NAME", shell_complete=_complete_modules,
              help="One module's diagram (`modes`: the mode machine).")
@click.option("-f", "--format", "fmt", type=click.Choice(["dot", "mermaid", "svg", "png", "pdf"]),
              default=None, help="Output format (default: from -o's suffix, else dot).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write here instead of stdout.")
def graph(spec, only, fmt, output):
    """Draw the modules' and modes' state diagrams.

    Each state shows its potential vector and the events it emits; a legend below the
    machines explains the notation. SVG, PNG and PDF need Graphviz's `dot`.

    \b
      pfc graph specs/quadruped.pf -o quadruped.png
      pfc graph specs/quadruped.pf --module Avoid -f pdf -o avoid.pdf
      pfc graph specs/quadruped.pf -f mermaid
    """
    from . import diagram

    loaded, _, ok = _load_checked(spec)
    if not ok:
        sys.exit(EXIT_INVALID)
    names = [x.name for x in loaded.spec.modules] + ([diagram.MODES] if loaded.spec.modes else [])
    if only is not None and only not in names:
        from .diagnostics import did_you_mean
        hint = did_you_mean(only, names)
        _fail_usage(f"no module `{only}` in {spec}" + (f" ({hint})" if hint else f"; choose from {', '.join(names)}"))
    if fmt is None:
        suffix = output.rsplit(".", 1)[-1].lower() if output and "." in output else "dot"
        fmt = {"mmd": "mermaid", "gv": "dot"}.get(suffix, suffix)
        if fmt not in diagram.FORMATS:
            _fail_usage(f"cannot tell the format from `{output}`: give -f {'|'.join(diagram.FORMATS)}")
    if fmt == "mermaid":
        data = diagram.to_mermaid(loaded.spec, only).encode()
    else:
        data = diagram.to_dot(loaded.spec, only).encode()
        if fmt != "dot":
            try:
                data = diagram.render(data.decode(), fmt)
            except diagram.DotMissing as e:
                _fail_usage(str(e))
    if output is None:
        if fmt in ("png", "pdf"):
            _fail_usage(f"{fmt.upper()} is binary: give -o FILE")
        sys.stdout.write(data.decode())
    else:
        _write_output(output, data)
        click.echo(f"wrote {output}")


@main.command()
def lsp():
    """Serve the language server on stdio.

    Diagnostics as you type (those of `pfc check`), hover, go to definition, references,
    completion, formatting and the outline, for any editor that speaks LSP; docs/editors.md
    shows how to set up VS Code, Neovim and Emacs.

    \b
      pfc lsp      # started by the editor, not by hand
    """
    try:
        from .lsp import serve
    except ModuleNotFoundError as e:
        if (e.name or "").split(".")[0] not in ("pygls", "lsprotocol"):
            raise
        _fail_usage("pfc lsp needs pygls, which is not installed: pip install 'pfc[lsp]'")
    serve()


@main.command()
@click.argument("code")
def explain(code):
    """Explain a diagnostic's code.

    What the code (the `E0203` of `error[E0203]`) means, an example that gets it, and the
    example fixed; docs/errors.md lists every code.

    \b
      pfc explain E0203
    """
    from .diagnostics import did_you_mean, explanation, explanations

    code = code.upper()
    text = explanation(code)
    if text is None:
        # a code mistyped: two digits swapped, or one digit wrong
        close = [c for c in explanations()["codes"] if len(c) == len(code) and c[0] == code[0] and
                 (sorted(c) == sorted(code) or sum(a != b for a, b in zip(c, code)) == 1)]
        hint = f"did you mean {' or '.join(f'`{c}`' for c in close[:3])}?" if close else \
            did_you_mean(code, explanations()["codes"])
        _fail_usage(f"no diagnostic has the code `{code}`" + (f": {hint}" if hint else "; docs/errors.md lists them"))
    click.echo(text)


def _scheduler_address(ctx, param, value):
    """A Dask scheduler's address: tcp://HOST:PORT (a bare HOST:PORT means tcp)."""
    if value is None:
        return None
    address = value if "://" in value else "tcp://" + value
    scheme, _, rest = address.partition("://")
    host, _, port = rest.rpartition(":")
    if scheme not in ("tcp", "tls", "inproc", "ucx", "ws", "wss") or not host or not port.isdigit():
        raise click.BadParameter(f"{value!r} is not a scheduler address; give tcp://HOST:PORT", param=param)
    return address


def _runner(jobs: int, scheduler: str | None):
    """Where runs go: the Dask cluster at `scheduler`, or `jobs` local processes."""
    from .sim import batch
    try:
        return batch.pool(jobs, scheduler)
    except batch.ClusterError as e:
        _fail_usage(str(e))


def _load_world(path: str, mission: str | None = None, spec=None, strict: bool = False):
    """The world, its mission replaced by the mission file's if one is given, the start checked
    against the spec's body; exit 1 on errors (and, with `strict`, on warnings)."""
    from .diagnostics import render_all, sources_of
    from .sim.world import WorldError, load_mission, load_world

    footprint = None
    if spec is not None:
        b = spec.body
        footprint = (float(spec.value(b.width)), float(spec.value(b.length)))
    current = path
    try:
        world = load_world(path, footprint=footprint) if footprint else load_world(path)
        if mission is not None:
            current = mission
            world = load_mission(mission, world)
    except WorldError as e:
        _fail_yaml(current, e.diagnostics)
    if spec is not None and spec.mission is None:
        click.echo(f"pfc: note: {spec.path} declares no mission, so no run reaches a goal: each runs to "
                   "--max-time (or until the robot is wedged) and reports reached_goal false", err=True)
    if world.warnings:
        click.echo(render_all(list(world.warnings), sources_of(world.warnings)), err=True)
        if strict:
            click.echo(f"{current}: {_count(len(world.warnings), 'warning')}, errors under --strict", err=True)
            sys.exit(EXIT_INVALID)
    return world


def _fail_yaml(path: str, diagnostics) -> None:
    """Print a YAML file's diagnostics with its lines and exit 1 (2 if it cannot be read)."""
    _print_yaml(path, diagnostics)
    sys.exit(EXIT_INVALID)


def _print_yaml(path: str, diagnostics) -> None:
    """A YAML file's diagnostics with the lines they point at, and their count (exit 2 if the
    file cannot be read at all)."""
    from .diagnostics import render_all, sources_of

    unreadable = [d for d in diagnostics if d.span is None]
    if unreadable:
        _fail_usage(unreadable[0].message)
    click.echo(render_all(diagnostics, sources_of(diagnostics)), err=True)
    click.echo(f"{path}: {_count(len(diagnostics), 'error')}", err=True)


@main.command()
@click.argument("spec", **SPEC_FILE)
@click.option("--world", "world_path", required=True, **YAML_FILE, help="A world file (YAML).")
@click.option("--mission", type=click.Path(dir_okay=False), help="A mission file (YAML) instead of the world's.")
@click.option("--headless", is_flag=True, help="No view: run as fast as possible.")
@click.option("--json", "as_json", is_flag=True, help="Print the run's metrics as JSON.")
@click.option("--trace", type=click.Path(dir_okay=False), help="Write every tick as a JSON line here.")
@click.option("--arbiter", type=click.Choice(["potential", "subsumption"]), help="Default: the spec's.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of all the simulated noise.")
@click.option("--max-time", type=float, default=600.0, show_default=True, help="Simulated seconds at most.")
@click.option("--strict", is_flag=True, help="Treat warnings (the spec's, the world's) as errors.")
@click.option("--plot", type=click.Path(dir_okay=False), help="Draw the run's track, by mode, as PNG here.")
@click.option("--gif", type=click.Path(dir_okay=False), help="Animate the run as a GIF here.")
def sim(spec, world_path, mission, headless, as_json, trace, arbiter, seed, max_time, strict, plot, gif):
    """Simulate SPEC's controller in a world.

    The compiled controller drives the simulated robot; the run ends at the goal, when the
    robot is wedged, or after --max-time simulated seconds.

    \b
      pfc sim specs/quadruped.pf --world specs/worlds/paper_corridor.yaml
      pfc sim specs/quadruped.pf --world specs/worlds/u_trap.yaml --headless --plot run.png --gif run.gif
    """
    import json

    from .sim.engine import compiled_controller, footprint_of, run

    loaded, _, ok = _load_checked(spec, strict)
    if not ok:
        sys.exit(EXIT_INVALID)
    world = _load_world(world_path, mission, loaded.spec, strict)
    if not headless and not (sys.stdout.isatty() and sys.stdin.isatty()):
        _fail_usage("the live view needs a terminal: add --headless to run without it")
    package = compiled_controller(loaded.spec, loaded.sources)
    record = [] if plot or gif else None          # the per-tick poses only when a picture is asked for
    stopped = False                               # by the user, in the live view
    from .util import open_output
    try:
        out = open_output(trace) if trace else None
    except OSError as e:
        _fail_usage(f"{trace}: cannot write the trace: {e.strerror}")
    try:
        if headless:
            metrics, _ = run(package, world, seed=seed, arbiter=arbiter, max_time=max_time, trace=out, record=record)
        else:
            from .sim.engine import Simulation, trace_header
            from .sim.view import SimSource, show
            simulation = Simulation(package, world, seed, arbiter, record=record)
            if out:
                out.write(trace_header(simulation) + "\n")
            source = SimSource(simulation, max_time, out)
            show(source, f"pfc sim {spec} on {world.name}, seed {seed}")
            metrics, stopped = simulation.metrics(), source.quit
    except OSError as e:                          # the trace's disk filled, its reader went away
        if out is None:
            raise
        _fail_usage(f"{trace}: cannot write the trace: {e.strerror}")
    finally:
        if out:
            try:
                out.close()
            except OSError:
                pass
    if record is not None:
        from .sim import plot as pictures
        tables = package.tables
        title = f"{spec} on {world.name}: {metrics['outcome']} after {metrics['time_s']:g} s, " \
                f"{metrics['collisions']} collisions (arbiter {metrics['arbiter']}, seed {seed})"
        if plot:
            _write_output(plot, pictures.run_png(world, record, tables.MODES, title))
        if gif:
            _write_output(gif, pictures.run_gif(world, record, tables.MODES, footprint_of(tables), title,
                                                tables.PERIOD_MS / 1000))
    if as_json:
        click.echo(json.dumps(metrics))
    else:
        verdict = "reached the goal in" if metrics["reached_goal"] else \
            "stopped by the user after" if stopped else "did not reach the goal in"
        click.echo(f"{world.name}: {verdict} {metrics['time_s']:g} s ({metrics['ticks']} ticks), "
                   f"{metrics['collisions']} collisions, path {metrics['path_length_cm']:g} cm, "
                   f"min clearance {metrics['min_clearance_cm']} cm, {metrics['reversals']} reversals, "
                   f"final mode {metrics['final_mode']}, arbiter {metrics['arbiter']}, seed {seed}")


def _position(text: str | None):
    """--at: a tick (`120`) or a time in seconds (`30s`, `12.5s`)."""
    if text is None:
        return None
    try:
        return ("time_s", float(text[:-1])) if text.endswith("s") else ("tick", int(text))
    except ValueError:
        raise click.BadParameter(f"{text!r} is neither a tick (120) nor a time (30s)", param_hint="'--at'")


@main.command()
@click.argument("trace", type=click.Path(dir_okay=False))
@click.option("--world", "world_path", **YAML_FILE,
              help="draw this world under the run (a robot's log has none of its own)")
@click.option("--at", "at", metavar="TICK|Ns", help="start at this tick (120) or time (30s)")
def replay(trace, world_path, at):
    """Replay a trace or a robot's log.

    Plays a `pfc sim --trace` file or a robot's `--log` back in the live view.

    Keys: space pauses, n and b step forwards and backwards, [ and ] jump 10 s, g goes to a
    tick (or a time, typed with s), + and - change the speed, q quits.

    \b
      pfc replay run.jsonl
      pfc replay robot.log --at 30s
      pfc replay robot.log --world specs/worlds/t_junction.yaml
    """
    from .diagnostics import render_all
    from .sim.trace import TraceError, read_trace

    start = _position(at)

    try:
        header, frames = read_trace(trace)
    except TraceError as e:
        if e.diagnostic.span is None:
            _fail_usage(e.diagnostic.message)
        with open(trace, encoding="utf-8", errors="replace") as f:
            source = f.read()
        click.echo(render_all([e.diagnostic], {trace: source}), err=True)
        sys.exit(EXIT_INVALID)
    if not (sys.stdout.isatty() and sys.stdin.isatty()):
        _fail_usage("replay needs a terminal")
    world = _load_world(world_path) if world_path else None
    from .sim.view import TraceSource, show
    source = TraceSource(header, frames, world)
    if start is not None:
        source.seek(**{start[0]: start[1]})
    kind = "robot log" if "pfc_log" in header else "trace"
    show(source, f"pfc replay {trace} ({kind}{', ' + header['robot'] if 'robot' in header else ''})")


@main.command()
@click.argument("address")
@click.option("--world", "world_path", **YAML_FILE, help="draw this world under the robot's ticks")
def monitor(address, world_path):
    """Watch a running robot live.

    Its ticks, decisions, readings and link, as they come.

    The robot sends them: start its run loop with `--telemetry udp://THIS_MACHINE:PORT` (or a
    broadcast address), then listen here on PORT. Losing the telemetry never slows the robot.

    \b
      robot:   python -m quadruped --hardware hw.json --telemetry udp://192.168.1.20:5599
      laptop:  pfc monitor 5599
    """
    from .sim.monitor import LiveSource, listen_address

    try:
        where = listen_address(address)
    except ValueError as e:
        raise click.BadParameter(str(e), param_hint="'ADDRESS'")
    if not (sys.stdout.isatty() and sys.stdin.isatty()):
        _fail_usage("monitor needs a terminal")
    world = _load_world(world_path) if world_path else None
    try:
        source = LiveSource(where, world)
    except OSError as e:
        _fail_usage(f"cannot listen on udp://{where[0]}:{where[1]}: {e.strerror or e}")
    from .sim.view import show
    try:
        show(source, f"pfc monitor udp://{source.address[0]}:{source.address[1]}")
    finally:
        source.close()


@main.command()
@click.argument("spec", **SPEC_FILE)
@click.option("--world", "world_path", required=True, **YAML_FILE, help="A world file (YAML).")
@click.option("--mission", type=click.Path(dir_okay=False), help="A mission file (YAML) instead of the world's.")
@click.option("--seeds", type=click.IntRange(1, 100_000), default=20, show_default=True, help="Runs per arbiter.")
@click.option("--jobs", type=click.IntRange(1, 256), default=1, show_default=True, help="Parallel processes.")
@click.option("--scheduler", metavar="tcp://HOST:PORT", callback=_scheduler_address,
              help="Run each run as a task on this Dask scheduler's workers instead (pip install 'pfc[cluster]').")
@click.option("--max-time", type=float, default=600.0, show_default=True, help="Simulated seconds per run.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary (and every run) as JSON.")
@click.option("--plot", type=click.Path(dir_okay=False), help="Draw both arbiters' tracks to this PNG.")
@click.option("--strict", is_flag=True, help="Treat warnings (the spec's, the world's) as errors.")
@click.option("--coverage", "coverage_path", type=click.Path(dir_okay=False),
              help="Save the runs' coverage here (JSON) for `pfc coverage --from`.")
def compare(spec, world_path, mission, seeds, jobs, scheduler, max_time, as_json, plot, strict, coverage_path):
    """Compare PF and subsumption over many seeds.

    Runs both arbiters on one world, one run per seed, in parallel, and prints their success
    rates, times, collisions, path lengths and clearances side by side.

    \b
      pfc compare specs/quadruped.pf --world specs/worlds/u_trap.yaml --seeds 20
      pfc compare specs/quadruped.pf --world specs/worlds/paper_corridor.yaml --plot runs.png
      pfc compare specs/quadruped.pf --world specs/worlds/u_trap.yaml --scheduler tcp://10.0.0.5:8786
    """
    import json

    from .sim import batch

    loaded, _, ok = _load_checked(spec, strict)
    if not ok:
        sys.exit(EXIT_INVALID)
    if loaded.spec.subsumption is None:
        _fail_usage(f"{spec} declares no `subsumption` list to compare with")
    world = _load_world(world_path, mission, loaded.spec, strict)
    recorder = None
    if coverage_path:
        from .coverage import Recorder
        recorder = Recorder()
    runner = _runner(jobs, scheduler)
    try:
        if as_json:
            results = batch.compare(loaded, world, seeds, runner, max_time, recorder=recorder)
        else:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
            with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                          TimeElapsedColumn(), transient=True) as bar:
                task = bar.add_task(f"{world.name}: 2 arbiters x {seeds} seeds", total=2 * seeds)
                results = batch.compare(loaded, world, seeds, runner, max_time,
                                        progress=lambda: bar.advance(task), recorder=recorder)
    except batch.ClusterError as e:
        _fail_usage(str(e))
    finally:
        runner.close()
    summary = batch.summarise(results)
    if coverage_path:
        _write_output(coverage_path, json.dumps(recorder.data, sort_keys=True) + "\n")
    if plot:
        _write_output(plot, batch.plot(world, results, f"{world.name}: {seeds} seeds per arbiter ({loaded.spec.path})"))
    if as_json:
        click.echo(json.dumps({"world": world.name, "seeds": seeds, "summary": summary,
                               "runs": [m for m, _ in results]}))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{world.name}: PF vs subsumption, {seeds} seeds each")
    table.add_column("")
    for arbiter in summary:
        table.add_column(arbiter, justify="right")
    rows = [("success rate", "success_rate", "{:.0%}"), ("mean time (s)", "mean_time_s", "{:.1f}"),
            ("median time (s)", "median_time_s", "{:.1f}"), ("collisions (mean)", "mean_collisions", "{:.2f}"),
            ("path length (cm, mean)", "mean_path_length_cm", "{:.0f}"),
            ("min clearance (cm, mean)", "mean_min_clearance_cm", "{:.1f}"),
            ("reversals (mean)", "mean_reversals", "{:.1f}"),
            ("blocked ticks (mean)", "mean_blocked_ticks", "{:.2f}")]
    for label, key, fmt in rows:
        table.add_row(label, *("-" if summary[a][key] is None else fmt.format(summary[a][key]) for a in summary))
    table.add_row("goal / wedged / timeout", *(" / ".join(str(summary[a]["outcomes"][o]) for o in
                                                          ("goal", "wedged", "timeout")) for a in summary))
    Console().print(table)
    if plot:
        click.echo(f"wrote {plot}")


class _GreedyOptions(click.Command):
    """A command whose options in `greedy` take every value up to the next option:
    `--worlds a.yaml b.yaml --seeds 5` is `--worlds a.yaml --worlds b.yaml --seeds 5`."""
    greedy = ("--worlds", "--holdout")

    def parse_args(self, ctx, args):
        out, taking, took = [], None, True
        for arg in args:
            if arg.startswith("-") and arg != "-":
                if not took:
                    raise click.BadOptionUsage(taking, f"Option '{taking}' requires an argument.", ctx)
                taking, took = (arg, False) if arg in self.greedy else (None, True)
                if taking is None:
                    out.append(arg)
            elif taking is not None:
                out += [taking, arg]
                took = True
            else:
                out.append(arg)
        if not took:
            raise click.BadOptionUsage(taking, f"Option '{taking}' requires an argument.", ctx)
        return super().parse_args(ctx, out)


@main.command(cls=_GreedyOptions)
@click.argument("spec", **SPEC_FILE)
@click.option("--worlds", "world_paths", multiple=True, required=True, **YAML_FILE,
              help="Search on these worlds: --worlds A.yaml B.yaml ...")
@click.option("--holdout", "holdout_paths", multiple=True, **YAML_FILE,
              help="Report on these worlds too, never searched on: --holdout C.yaml ...")
@click.option("--seeds", type=click.IntRange(1, 10_000), default=5, show_default=True, help="Runs per world and candidate.")
@click.option("--trials", type=click.IntRange(1, 100_000), default=30, show_default=True,
              help="Candidates in all, the spec as written first (a resumed study counts those it holds).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write the tuned spec here.")
@click.option("--study", "study_path", type=click.Path(dir_okay=False),
              help="Keep the study in this SQLite file; an interrupted tune resumes from it.")
@click.option("--seed", type=int, default=0, show_default=True, help="The sampler's seed.")
@click.option("--jobs", type=click.IntRange(1, 256), default=1, show_default=True, help="Parallel processes.")
@click.option("--scheduler", metavar="tcp://HOST:PORT", callback=_scheduler_address,
              help="Run each run as a task on this Dask scheduler's workers instead (pip install 'pfc[cluster]').")
@click.option("--max-time", type=float, default=600.0, show_default=True, help="Simulated seconds per run.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False),
              help="Draw the search's history, the constants' importances and the tracks before and after here.")
@click.option("--json", "as_json", is_flag=True, help="Print the outcome as JSON.")
def tune(spec, world_paths, holdout_paths, seeds, trials, output, study_path, seed, jobs, scheduler, max_time,
         plots_dir, as_json):
    """Tune SPEC's `tune` constants for success on a set of worlds.

    Tries candidate values of the constants the spec marks (`const X = 6 tune 2 .. 10`) with
    optuna's TPE sampler, the spec as written first. Every candidate, printed by pfc's printer,
    must pass what `pfc check --strict` demands before it is simulated; one that does not is
    counted as unsafe and never scored. Safe ones run on every --worlds world for every seed,
    scored by success, then blocked ticks and collisions, then time. --holdout worlds judge the
    best candidate against the spec as written, unseen by the search.

    \b
      pfc tune specs/quadruped.pf --worlds specs/worlds/u_trap.yaml specs/worlds/t_junction.yaml \\
          --holdout specs/worlds/paper_corridor.yaml --trials 40 --study tune.db -o tuned.pf
    """
    import json

    from . import tune as tuning
    from .sim import batch

    loaded, _, ok, _ = _checked(spec, strict=True, exhaustive=False)
    if not ok:
        sys.exit(EXIT_INVALID)
    worlds = [_load_world(path, None, loaded.spec) for path in world_paths]
    holdouts = [_load_world(path, None, loaded.spec) for path in holdout_paths]
    names = [w.name for w in worlds + holdouts]
    if len(set(names)) < len(names):
        _fail_usage("two worlds share a name: " + ", ".join(sorted({n for n in names if names.count(n) > 1})))
    arbiter = loaded.spec.arbiter.kind if loaded.spec.arbiter else "potential"
    runner = _runner(jobs, scheduler)
    try:
        try:
            tuner = tuning.Tuner(loaded, worlds, seeds, runner, max_time, seed, study_path, arbiter)
        except tuning.TuneError as e:
            _fail_usage(str(e))
        try:
            _tune_search(tuner, trials, as_json)
        except batch.ClusterError as e:
            _fail_usage(f"{e}; the study keeps what was done" if study_path else str(e))
        except KeyboardInterrupt:
            held = len(tuner.finished())
            where = (f"; `pfc tune` with the same arguments resumes from {study_path}" if study_path
                     else " (give --study FILE to be able to resume)")
            click.echo(f"pfc: interrupted after {_count(held, 'candidate')} of {trials}{where}", err=True)
            sys.exit(130)
        first = tuner.candidates()[0]
        if first.unsafe:
            click.echo(f"pfc: {spec} as written fails `pfc check --strict`, so no candidate was tried:\n  "
                       + "\n  ".join(first.unsafe), err=True)
            sys.exit(EXIT_INVALID)
        try:
            outcome = tuning.outcome(tuner, holdouts, trails=plots_dir is not None)
        except batch.ClusterError as e:
            _fail_usage(str(e))
    finally:
        runner.close()
    tuned = tuning.candidate(loaded, outcome["best"]["values"])
    if output:
        _write_output(output, tuned)
    if plots_dir:
        import os
        try:
            os.makedirs(plots_dir, exist_ok=True)
        except OSError as e:
            _fail_usage(f"{plots_dir}: cannot create: {e.strerror or e}")
        for name, data in tuning.plots(tuner, outcome, holdouts).items():
            _write_output(os.path.join(plots_dir, name), data)
    outcome.pop("tracks", None)
    if as_json:
        click.echo(json.dumps(outcome, sort_keys=True))
        return
    tuning.report(outcome, tuning.diff(loaded, outcome["before"]["values"], outcome["best"]["values"]))
    if output:
        click.echo(f"wrote {output}")
    if plots_dir:
        click.echo(f"wrote the plots to {plots_dir}")


def _tune_search(tuner, trials: int, quiet: bool):
    """Candidates until `trials` are held, with a progress bar (unless quiet); none after the
    spec as written when it is unsafe itself. The study is read once: each step adds one."""
    found = tuner.candidates()

    def more():
        return len(found) < trials and not (found and found[0].unsafe is not None)

    if quiet:
        while more():
            found.append(tuner.step())
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    runs = len(tuner.worlds) * tuner.seeds
    with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), transient=True) as bar:
        overall = bar.add_task(_best_so_far(found), total=trials, completed=min(len(found), trials))
        current = bar.add_task("  runs of this candidate", total=runs)
        while more():
            bar.reset(current, total=runs)
            found.append(tuner.step(progress=lambda: bar.advance(current)))
            bar.update(overall, completed=len(found), description=_best_so_far(found))


def _best_so_far(found) -> str:
    from . import tune as tuning

    unsafe = sum(c.unsafe is not None for c in found)
    best = tuning.best_of(found)
    if best is None:
        return f"candidates ({unsafe} unsafe)"
    rate = tuning.pooled(best.per_world)["success_rate"]
    return f"candidates: best so far #{best.number}, {rate:.0%} success ({unsafe} unsafe)"


@main.command()
@click.argument("spec", **SPEC_FILE)
@click.option("--world", "world_paths", multiple=True, **YAML_FILE, help="Run on this world (repeatable).")
@click.option("--seeds", type=click.IntRange(1, 100_000), default=5, show_default=True,
              help="Runs per world and arbiter.")
@click.option("--arbiter", type=click.Choice(["potential", "subsumption", "both"]), help="Default: the spec's.")
@click.option("--max-time", type=float, default=600.0, show_default=True, help="Simulated seconds per run.")
@click.option("--from", "saved", multiple=True, type=click.Path(dir_okay=False),
              help="Add coverage saved by `pfc compare --coverage` (repeatable).")
@click.option("--html", "html_path", type=click.Path(dir_okay=False), help="Write the annotated spec here.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def coverage(spec, world_paths, seeds, arbiter, max_time, saved, html_path, as_json):
    """Show what runs of SPEC exercised.

    Runs SPEC on each world for --seeds seeds, adds saved coverage, and reports the states,
    transitions, guard outcomes, modes, mode switches and table cells the runs exercised,
    those they never did, and those the exhaustive checks prove no run can reach, each with
    its spec line. --html writes the spec's files with every line coloured by its hits.

    \b
      pfc coverage specs/quadruped.pf --world specs/worlds/paper_corridor.yaml --seeds 10
      pfc compare specs/quadruped.pf --world specs/worlds/u_trap.yaml --coverage u.json
      pfc coverage specs/quadruped.pf --from u.json --html coverage.html
    """
    import json

    from . import coverage as cov
    from .codegen import spec_digest
    from .sim.engine import compiled_controller, run

    if not world_paths and not saved:
        _fail_usage("give --world to run the spec, or --from to read saved coverage")
    loaded, _, ok = _load_checked(spec)
    if not ok:
        sys.exit(EXIT_INVALID)
    default = loaded.spec.arbiter.kind if loaded.spec.arbiter else "potential"
    arbiters = ("potential", "subsumption") if arbiter == "both" else (arbiter or default,)
    if "subsumption" in arbiters and loaded.spec.subsumption is None:
        _fail_usage(f"{spec} declares no `subsumption` list")
    worlds = [_load_world(path, None, loaded.spec) for path in world_paths]
    recorder = cov.Recorder()
    if worlds:
        package = compiled_controller(loaded.spec, loaded.sources)
        for world in worlds:
            for a in arbiters:
                for seed in range(seeds):
                    run(package, world, seed=seed, arbiter=a, max_time=max_time, recorder=recorder)
    digest = spec_digest(loaded.spec, loaded.sources)[0]
    for path in saved:
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
            if not isinstance(data, dict) or data.get("spec_sha256") != digest:
                raise cov.CoverageError(f"not coverage of this version of {spec}")
            recorder.add(data)
        except OSError as e:
            _fail_usage(f"{path}: cannot read: {e.strerror or e}")
        except (ValueError, cov.CoverageError) as e:
            _fail_usage(f"{path}: {e}")
    report = cov.build(loaded.spec, recorder.data, cov.prove(loaded.spec, sorted(recorder.data["runs"]) or arbiters))
    if html_path:
        _write_output(html_path, cov.html(report, loaded.spec, loaded.sources))
    if as_json:
        click.echo(cov.as_json(report))
        return
    from rich.console import Console
    cov.terminal(report, Console())
    if html_path:
        click.echo(f"wrote {html_path}")


def _load_profile(path: str, spec=None) -> dict:
    from .hardware import YamlError, load_profile

    try:
        return load_profile(path, spec)
    except YamlError as e:
        _fail_yaml(path, e.diagnostics)


@main.command()
@click.argument("profile", type=click.Path(dir_okay=False))
@click.option("--spec", type=click.Path(dir_okay=False), help="Check the profile against this spec's sensors.")
@click.option("-o", "--output", type=click.Path(dir_okay=False), help="Write it as JSON (what the robot reads).")
def hardware(profile, spec, output):
    """Check a hardware profile.

    Validates the ports, frame order, calibration, period and watchdog of PROFILE (YAML), against
    a spec's sensors with --spec, and writes it as the JSON the robot reads with -o.

    \b
      pfc hardware specs/hardware/quadruped.yaml --spec specs/quadruped.pf -o hw.json
    """
    import json

    loaded_spec = None
    if spec:
        loaded, _, ok = _load_checked(spec)
        if not ok:
            sys.exit(EXIT_INVALID)
        loaded_spec = loaded.spec
    data = _load_profile(profile, loaded_spec)
    if output:
        _write_output(output, json.dumps(data, indent=2, sort_keys=True) + "\n")
        click.echo(f"wrote {output}")
    else:
        click.echo(f"{profile}: ok: sensors on {data['sensors']['port']}, motors on {data['motors']['port']}")


@main.command()
@click.argument("spec", **SPEC_FILE)
@click.option("--world", "world_path", required=True, **YAML_FILE)
@click.option("--hardware", "profile_path", required=True, type=click.Path(dir_okay=False),
              help="The hardware profile the controller will use (frame order, calibration, period).")
@click.option("--ports", "ports_file", type=click.Path(dir_okay=False), help="Write the two device paths here (JSON).")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--max-time", type=float, default=300.0, show_default=True, help="Real seconds to run at most.")
@click.option("--corrupt", type=float, default=0.0, help="Probability that each sent byte is corrupted.")
@click.option("--drop", type=float, default=0.0, help="Probability that a sensor frame is not sent.")
@click.option("--silence-at", type=float, help="Stop sending sensor frames at this second (--fault silence) ...")
@click.option("--silence-for", type=float, default=2.0, show_default=True, help="... for this long.")
@click.option("--fault", type=click.Choice(list(FAULTS)), help="Send this fault instead of sensor frames "
              "(see docs/reliability.md) ...")
@click.option("--fault-at", type=float, default=3.0, show_default=True, help="... from this second ...")
@click.option("--fault-for", type=float, default=2.0, show_default=True, help="... for this long.")
@click.option("--link-dir", type=click.Path(file_okay=False), help="Serve the ports as symlinks in this folder.")
@click.option("--reopen-at", type=float, help="Close and reopen both ports at this second (needs --link-dir).")
@click.option("--record", type=click.Path(dir_okay=False),
              help="Write each command the locomotion board received, with its time, and the fault's window (JSON).")
@click.option("--run", "package", type=click.Path(file_okay=False, exists=True),
              help="Start this compiled package against the emulated boards and show the run (hardware in the loop).")
@click.option("--trace", "trace_path", type=click.Path(dir_okay=False), help="With --run: write a trace pfc replay plays.")
@click.option("--robot-log", type=click.Path(dir_okay=False), help="With --run: the package's own --log.")
@click.option("--arbiter", type=click.Choice(["potential", "subsumption"]), help="With --run: the package's arbiter.")
@click.option("--headless", is_flag=True, help="With --run: no view; print the metrics as JSON.")
@click.option("--telemetry", multiple=True, metavar="udp://HOST:PORT",
              help="With --run: the package's telemetry to `pfc monitor` there as well.")
def emulate(spec, world_path, profile_path, ports_file, seed, max_time, corrupt, drop, silence_at, silence_for,
            fault, fault_at, fault_for, link_dir, reopen_at, record, package, trace_path, robot_log, arbiter, headless,
            telemetry):
    """Emulate the robot's boards on pseudo-terminals.

    The simulated robot's sensor and locomotion boards, for a compiled controller to drive
    through its serial drivers. With --run PACKAGE it also starts the package against them, as the robot runs it, and shows
    the emulated robot live with the package's own decisions (or, --headless, prints the
    metrics); faults apply as without it. q, the time limit, the goal, or the package exiting
    ends the run: the package gets SIGTERM (it sends Stop), then the boards close.

    \b
      pfc emulate specs/quadruped.pf --world specs/worlds/t_junction.yaml \\
          --hardware specs/hardware/quadruped.yaml --run generated/quadruped --trace hil.jsonl
    """
    import json

    from .sim.emulate import Emulator, write_ports
    from .sim.engine import compiled_controller

    loaded, _, ok = _load_checked(spec)
    if not ok:
        sys.exit(EXIT_INVALID)
    world = _load_world(world_path, None, loaded.spec)
    profile = _load_profile(profile_path, loaded.spec)
    if reopen_at is not None and not link_dir:
        _fail_usage("--reopen-at needs --link-dir: a reopened pseudo-terminal gets a new path")
    if fault == "unplug" and not link_dir:
        _fail_usage("--fault unplug needs --link-dir: a port plugged back in gets a new path")
    if silence_at is not None:
        if fault is not None:
            _fail_usage("--silence-at is --fault silence: give one of them")
        fault, fault_at, fault_for = "silence", silence_at, silence_for
    try:
        if link_dir:
            import os
            os.makedirs(link_dir, exist_ok=True)
        emulator = Emulator(compiled_controller(loaded.spec, loaded.sources), world, profile, seed,
                            corrupt, drop, (fault, fault_at, fault_for), link_dir, reopen_at)
    except OSError as e:                  # a link folder that is a file, or holds a folder named `sensors`
        where = f"--link-dir {link_dir}" if link_dir else "pseudo-terminals"
        _fail_usage(f"{where}: {e.strerror or e}" + (f": {e.filename}" if e.filename else ""))
    if package is not None:
        _hardware_in_the_loop(emulator, package, profile_path, max_time, arbiter, robot_log, trace_path, headless,
                              record, spec, world.name, telemetry)
        return
    for flag, value in (("--trace", trace_path), ("--robot-log", robot_log), ("--arbiter", arbiter),
                        ("--headless", headless), ("--telemetry", telemetry)):
        if value:
            emulator.close()
            _fail_usage(f"{flag} goes with --run PACKAGE")
    ports = emulator.ports()
    click.echo(f"sensors: {ports['sensors']}\nmotors: {ports['motors']}", err=True)
    if ports_file:
        try:
            write_ports(ports_file, ports)
        except OSError as e:
            emulator.close()
            _fail_usage(f"{ports_file}: cannot write: {e.strerror or e}")
    try:
        metrics = emulator.run(max_time)
    except KeyboardInterrupt:
        emulator.ended = "interrupted"
        metrics = emulator.metrics()
    finally:
        emulator.close()
    if metrics["ended"] == "controller gone":
        click.echo(f"pfc emulate: the controller stopped reading the sensor port; ended after "
                   f"{metrics['ticks'] * emulator.period:.1f} s", err=True)
    if record:
        _write_output(record, json.dumps({"fault": metrics["fault"], "commands": emulator.commands}))
    click.echo(json.dumps(metrics))


def _hardware_in_the_loop(emulator, package, profile_path, max_time, arbiter, robot_log, trace_path, headless,
                          record, spec, world_name, telemetry=()):
    import json
    import os

    from .sim.engine import trace_header
    from .sim.hil import HilSource

    if not os.path.isfile(os.path.join(package, "__main__.py")):
        emulator.close()
        _fail_usage(f"--run {package}: not a compiled package (no __main__.py): pfc compile writes one")
    from .runtime.drivers import telemetry_address
    for url in telemetry:
        try:
            telemetry_address(url)
        except ValueError as e:
            emulator.close()
            _fail_usage(f"--telemetry: {e}")
    if not headless and not (sys.stdout.isatty() and sys.stdin.isatty()):
        emulator.close()
        _fail_usage("the view needs a terminal: give --headless")
    trace = None
    if trace_path:
        try:
            trace = open(trace_path, "w", encoding="utf-8")
        except OSError as e:
            emulator.close()
            _fail_usage(f"{trace_path}: cannot write: {e.strerror or e}")
        trace.write(trace_header(emulator.sim) + "\n")
    source = HilSource(emulator, package, profile_path, max_time, arbiter, robot_log, trace, telemetry)
    try:
        if headless:
            source.run_headless()
        else:
            from .sim.view import show
            show(source, f"pfc emulate {spec} on {world_name}, running {os.path.basename(package.rstrip(os.sep))}")
    except KeyboardInterrupt:
        pass
    finally:
        source.end("closed")
        errors = source.package_errors()
        source.close()
        if trace is not None:
            trace.close()
    metrics = source.metrics()
    if record:
        _write_output(record, json.dumps({"fault": metrics["fault"], "commands": emulator.commands}))
    if metrics["package_exit"] != 0 and errors.strip():
        click.echo(f"pfc: the package exited {metrics['package_exit']}:\n{errors.rstrip()}", err=True)
    click.echo(json.dumps(metrics))
    if metrics["ended"] == "the package exited" and metrics["package_exit"] != 0:
        sys.exit(EXIT_INVALID)


@main.command()
@click.argument("package", required=False, type=click.Path(file_okay=False, exists=True))
@click.option("--to", "target", required=True, help="A local folder, or [user@]host:/path over ssh.")
@click.option("--dry-run", is_flag=True, help="Say what would change; change nothing.")
@click.option("--reload", "reload", is_flag=True,
              help="Have the loop running with --reload-from TARGET switch to it (once it verifies there).")
@click.option("--list", "list_", is_flag=True, help="List the versions on the target: which is current, which previous.")
@click.option("--rollback", is_flag=True, help="Make the previous version current again (with --reload: live).")
@click.option("--port", type=int, help="ssh port.")
@click.option("--identity", type=click.Path(dir_okay=False), help="ssh private key.")
@click.option("--ssh-option", "ssh_options", multiple=True, help="Passed to ssh and scp as -o OPTION.")
def deploy(package, target, dry_run, reload, list_, rollback, port, identity, ssh_options):
    """Deploy a package to the robot, atomically.

    Copies a compiled PACKAGE to a local folder or over ssh as a new version, checks it there,
    and swaps it in atomically; --list and --rollback work on what is on the target.

    \b
      pfc deploy generated/quadruped --to robot@192.168.1.7:/opt/pfc --reload
      pfc deploy --to robot@192.168.1.7:/opt/pfc --list
      pfc deploy --to robot@192.168.1.7:/opt/pfc --rollback --reload
    """
    from . import deploy as d

    if list_ and rollback:
        _fail_usage("--list and --rollback: give one of them")
    if (list_ or rollback) and package:
        _fail_usage(f"--{'list' if list_ else 'rollback'} takes no PACKAGE: it works on what is on the target")
    if not (list_ or rollback) and not package:
        _fail_usage("give the PACKAGE to deploy (or --list, or --rollback)")
    try:
        host, path = d.parse_target(target)
        options = (["-p", str(port)] if port else []) + (["-i", identity] if identity else [])
        for opt in ssh_options:
            options += ["-o", opt]
        if list_:
            steps = d.versions_local(path) if host is None else d.versions_ssh(host, path, options)
        elif rollback:
            steps = d.rollback_local(path, reload) if host is None else d.rollback_ssh(host, path, options, reload)
        elif host is None:
            steps = d.deploy_local(package, path, dry_run, reload)
        else:
            steps = d.deploy_ssh(package, host, path, options, dry_run, reload)
    except d.DeployError as e:
        click.echo(f"pfc: error: {e}", err=True)
        sys.exit(EXIT_INVALID)
    except OSError as e:
        click.echo(f"pfc: error: {e}; the live version is unchanged", err=True)
        sys.exit(EXIT_INVALID)
    click.echo(("dry run: " if dry_run else "") + "\n".join(steps))


if __name__ == "__main__":
    main()
