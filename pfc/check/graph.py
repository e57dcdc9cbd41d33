"""Graph checks with networkx on every module's state machine and on the mode machine.

A machine's states are nodes and its transitions edges. Two properties are checked:
every state is reachable from the initial one, and no set of states is a trap, i.e. a
strongly connected component with no way out that does not contain the initial (normal
operating) state and declares none of its states `final`.
"""

from __future__ import annotations

import networkx as nx

from .. import model as m
from ..diagnostics import ERROR, Diagnostic


def machine(states, name=lambda s: s.name) -> nx.DiGraph:
    """The graph of states (or modes) and the transitions between declared ones, in source order."""
    g = nx.DiGraph()
    declared = {name(s) for s in states}
    for s in states:
        g.add_node(name(s), node=s)
    for s in states:
        for t in s.transitions:
            if t.target in declared:
                g.add_edge(name(s), t.target)
    return g


def _check_machine(kind: str, owner: str, states, out: list[Diagnostic]) -> None:
    initial = next((s for s in states if s.initial), None)
    if initial is None:
        return                        # reported by the semantic checks
    g = machine(states)
    reachable = nx.descendants(g, initial.name) | {initial.name}
    for s in states:
        if s.name not in reachable:
            out.append(Diagnostic(ERROR, f"{kind} `{s.name}` of {owner} can never be reached from "
                                         f"`{initial.name}`", s.span,
                                  "add a transition into it, or remove it", code="E0501"))
    condensed = nx.condensation(g)
    for component in nx.topological_sort(condensed):
        members = condensed.nodes[component]["members"]
        if condensed.out_degree(component) or initial.name in members:
            continue
        if not members & reachable:
            continue                  # already reported as unreachable
        nodes = [s for s in states if s.name in members]    # source order
        if any(s.final for s in nodes):
            continue
        first = nodes[0]
        if len(nodes) == 1:
            message = f"{kind} `{first.name}` of {owner} has no way back to `{initial.name}`"
        else:
            names = ", ".join(f"`{s.name}`" for s in nodes)
            message = f"{kind}s {names} of {owner} form a trap with no way back to `{initial.name}`"
        out.append(Diagnostic(ERROR, message, first.span,
                              "add a transition out, or mark it `final` if the robot is meant to stay", code="E0502"))


def check(spec: m.Spec) -> list[Diagnostic]:
    out: list[Diagnostic] = []
    for mod in spec.modules:
        if not mod.stateless:
            _check_machine("state", f"module `{mod.name}`", mod.states, out)
    if spec.modes:
        _check_machine("mode", "the event modes", spec.modes, out)
    return out
