"""What became of the objects earlier releases left (plans).

A scene of a plan step holds ``placed`` objects (:class:`qsrsim.world.
scene.Placed`): dynamic bodies at rest where the earlier releases of the
plan left them.  A release of the step is desired only when each of them
still holds its goal atoms at the end.  Python measures each placed
object's final state with that object's own measurement model (markers
over its own target); the vocabulary describes it, one grounding per
placed object and batch; the facts ``kept_holds(I,K,A,P)`` carry the
description into the labelling grounding, where ``logic/labels.lp``
decides (``kept_goal/3``, ``kept_broken/2``).  Python decides nothing.
"""

from __future__ import annotations

from qsrsim.core import asp
from qsrsim.describe import schema
from qsrsim.describe.vocabulary import DESCRIPTION_FILES
from qsrsim.world.measure import measure_table


def kept_goal_facts(scene) -> str:
    """``kept_goal(K,A,P)`` of every placed object K of ``scene``."""
    return "".join(f"kept_goal({p.body.name},{a},{pred}).\n"
                   for p in scene.placed for a, pred in p.goal)


def describe_states(model, facts: str, states, instances, consts=None, logic=()) -> dict:
    """Holds of the final states ``final(I)`` of one object over its target:
    {instance: {aspect: predicate}}, in one grounding of the description
    vocabulary (``model``: that pair's measurement model, ``facts`` its
    scene facts; the states compact)."""
    out: dict = {}
    if not len(instances):
        return out
    rows = schema.measured_rows(measure_table(model, list(states)),
                                lambda j: schema.term_final(instances[j]))
    symbols = schema.measured_symbols([("final", i, r) for i, r in zip(instances, rows)])
    shown = asp.solve(asp.encoding_paths(DESCRIPTION_FILES, logic), facts, consts or {},
                      symbols=symbols)
    for s in asp.atoms(shown, "holds", 3):
        term = s.arguments[0]
        if term.name != "final":
            continue
        out.setdefault(term.arguments[0].number, {})[str(s.arguments[1])] = str(s.arguments[2])
    return out


def describe_placed(scene, states_by_object, instances) -> dict:
    """Holds of the placed objects' final states: {(instance, object): {aspect: pred}}.

    ``states_by_object[k]`` lists the final states (``BodyState``) of
    placed object k, one per instance of ``instances``.  One grounding of
    the description vocabulary per placed object.
    """
    out: dict = {}
    for item, states in zip(scene.placed, states_by_object):
        got = describe_states(item.model, item.facts, states, instances,
                              item.consts, scene.logic)
        out.update(((i, item.body.name), h) for i, h in got.items())
    return out


def kept_facts(scene, rollouts, first: int) -> dict[int, str]:
    """``kept_holds(I,K,A,P)`` facts per usable instance ``first + k`` of
    ``rollouts`` (the text added to the instance's labelling input)."""
    if not scene.placed:
        return {}
    ok = [k for k, r in enumerate(rollouts) if r.ok and len(r.others) == len(scene.placed)]
    instances = [first + k for k in ok]
    per_object = [[rollouts[k].others[j] for k in ok] for j in range(len(scene.placed))]
    holds = describe_placed(scene, per_object, instances)
    text: dict[int, str] = {i: "" for i in instances}
    for (i, name), preds in sorted(holds.items()):
        text[i] += "".join(f"kept_holds({i},{name},{a},{p}).\n" for a, p in sorted(preds.items()))
    return text
