"""The success rate of a release under uncertainty, and a robust sVal.

A robot never releases exactly at the state it was told, and the real
mass, friction and bounce differ from the scene file.  A scene's
``[uncertainty]`` says by how much; here a state is released ``k`` times,
trial ``t`` with the execution noise and the physical factors of stream
``t`` (:mod:`qsrsim.sample.uncertainty`), every trial simulated and
labelled in ASP like a sampled instance, and the share of desired
outcomes is reported with its Wilson 95 % interval.  Every candidate meets
the same ``k`` draws (common random numbers), so differences between
candidates are differences of the states, not of the luck.

The robust sVal is picked among candidate states (:func:`candidates`),
each inside the step-2 limits, matching S_init, and allowed by
``logic/allowed.lp``: the one with the highest Wilson lower bound; among
those statistically level with it (success rate at least that lower
bound), the one with the largest :func:`margin` to the limits and to the
region N-Bins refuses.  The winner and sVal are then released ``k`` times
more on fresh draws (``seed + 1``), so the reported rates carry no
selection bias.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from qsrsim.allow.query import conditions_batch
from qsrsim.core import asp
from qsrsim.core.errors import InputError
from qsrsim.core.params import PARAMETERS
from qsrsim.core.stats import wilson_interval
from qsrsim.describe import schema
from qsrsim.describe.example import holds_by_state
from qsrsim.describe.vocabulary import DESCRIPTION_FILES
from qsrsim.sample.sampling import label_states
from qsrsim.sample.uncertainty import TRIAL_FACTOR_TAG, add_noise, draw_factors, factor_names
from qsrsim.world.measure import BodyState

#: trials per state unless told otherwise
TRIALS = 200
#: parameters (by weight) whose strongest bins are combined into candidates
COMBINE_PARAMETERS = 2
#: strongest bins per such parameter
COMBINE_BINS = 3
#: aspects in which a candidate must hold S_init's predicate: the pose
#: (P1 connectedness, P2 direction, P3 orientation).  The velocity aspects
#: are left out: the step-2 bands of ``at_rest`` / ``not_rotating``
#: (``rest_vel_band``, ``rest_spin_band``) are wider than the vocabulary's
#: tolerances, so most sampled states, and sVal, are "moving" initially.
MATCH_ASPECTS = ("p1", "p2", "p3")


@dataclass
class SuccessRate:
    """``successes`` of ``trials`` noisy releases of ``state`` (SI) were desired.

    ``unusable`` trials (the simulation went wrong, e.g. the noisy state
    starts inside the table) count as failures.
    """

    state: np.ndarray
    trials: int
    successes: int
    unusable: int = 0

    @property
    def rate(self) -> float:
        return self.successes / self.trials if self.trials else float("nan")

    @property
    def interval(self) -> tuple[float, float]:
        return wilson_interval(self.successes, self.trials)

    def as_json(self) -> dict:
        lo, hi = self.interval
        return {"state": {p: float(v) for p, v in zip(PARAMETERS, self.state)},
                "trials": self.trials, "successes": self.successes, "rate": self.rate,
                "lower": lo, "upper": hi, "unusable": self.unusable}


def require_uncertainty(scene) -> None:
    """An :class:`InputError` unless the scene has an ``[uncertainty]`` table."""
    unc = scene.uncertainty
    if unc is None or not (unc.factors or any(unc.noise.values())):
        raise InputError(f"{scene.path}: no [uncertainty] table (or every range and noise "
                         "is empty): every trial would be the same release")


def check_match(scene, result) -> None:
    """The results must be about the scene's action and objects."""
    got = (result.action, result.object1, result.object2)
    want = (scene.action, scene.object1.name, scene.object2.name)
    if got != want:
        raise InputError(f"{scene.path}: results are for {got[0]}({got[1]}, {got[2]}), "
                         f"the scene is {want[0]}({want[1]}, {want[2]})")
    if list(result.parameters) != list(PARAMETERS):
        raise InputError("results: not a model of the twelve release parameters")


def success_rates(scene, description, states, k: int = TRIALS, seed: int = 0,
                  jobs: int = 1) -> list[SuccessRate]:
    """Release each state (SI, (m, 12)) ``k`` times under the scene's uncertainty.

    Trial ``t`` of every state has the noise and factors of stream ``t`` of
    ``seed``; all ``m * k`` trials are simulated in parallel and labelled
    in ASP in batches.
    """
    if k <= 0:
        raise InputError(f"-k {k}: the number of trials must be positive")
    states = np.atleast_2d(np.asarray(states, dtype=float))
    unc = scene.uncertainty
    trials = range(k)
    noisy = np.vstack([add_noise(s, unc, seed, trials) for s in states])
    factors = None
    if factor_names(unc):
        factors = np.tile(draw_factors(unc, seed, trials, tag=TRIAL_FACTOR_TAG),
                          (len(states), 1))
    rows = label_states(scene, description, noisy, jobs, factors)
    out = []
    for c, s in enumerate(states):
        mine = rows[c * k:(c + 1) * k]
        out.append(SuccessRate(state=s.copy(), trials=k,
                               successes=sum(1 for r in mine if r["label"] == 1),
                               unusable=sum(1 for r in mine if r["label"] is None)))
    return out


# ----------------------------------------------------------------------
# candidates

def _limits_int(result) -> np.ndarray:
    """(12, 2) step-2 limits in integer units: the outer edges of the bins."""
    return np.array([[e[0], e[-1]] for e in result.edges], dtype=float)


def _bin_value(result, f: int, lo_edge: float, hi_edge: float) -> int:
    """The integer nearest the middle of ``[lo_edge, hi_edge]`` inside the limits."""
    lim = _limits_int(result)[f]
    v = int(round((lo_edge + hi_edge) / 2.0))
    return int(min(max(v, np.ceil(lim[0])), np.floor(lim[1])))


def box_centre(result) -> list[int]:
    """Per parameter, the middle of its longest run of bins of positive strength.

    The centre of the largest box of bins that N-Bins favours; a tie of
    lengths goes to the run of the larger total strength, a parameter
    without a positive bin keeps sVal's value.
    """
    out = []
    sval = result.int_sval()
    for f, (edges, strengths) in enumerate(zip(result.edges, result.strengths)):
        best, run = None, None
        for k, s in enumerate(list(strengths) + [0.0]):
            if s > 0:
                run = (run[0], k) if run else (k, k)
                continue
            if run:
                key = (run[1] - run[0], sum(strengths[run[0]:run[1] + 1]))
                if best is None or key > best[0]:
                    best = (key, run)
                run = None
        if best is None:
            out.append(sval[f])
        else:
            first, last = best[1]
            out.append(_bin_value(result, f, edges[first], edges[last + 1]))
    return out


def candidates(result, top_parameters: int = COMBINE_PARAMETERS,
               top_bins: int = COMBINE_BINS, extra=()) -> list[tuple[str, list[int]]]:
    """Named candidate states in integer units, without duplicates.

    ``sval``; ``box`` (:func:`box_centre`); and combinations of strong
    bins: for the ``top_parameters`` parameters of the largest weight,
    each takes the centre of one of its ``top_bins`` strongest bins, the
    others those of sVal (``combo_sval_*``) or of the box (``combo_box_*``);
    then ``extra`` (name, integer state) pairs, e.g. states of another
    allowed model.
    """
    sval, box = list(result.int_sval()), box_centre(result)
    found: list[tuple[str, list[int]]] = [("sval", sval), ("box", box)]
    order = np.argsort(-np.asarray(result.weights), kind="stable")[:top_parameters]
    choices = []
    for f in order:
        strengths = np.asarray(result.strengths[f])
        ks = np.argsort(-strengths, kind="stable")[:top_bins]
        choices.append([(int(f), int(k)) for k in ks if strengths[k] > 0])
    for base_name, base in (("sval", sval), ("box", box)):
        for combo in itertools.product(*choices):
            state = list(base)
            tag = []
            for f, k in combo:
                e = result.edges[f]
                state[f] = _bin_value(result, f, e[k], e[k + 1])
                tag.append(f"{result.parameters[f]}{k + 1}")
            found.append((f"combo_{base_name}_" + "_".join(tag), state))
    found += [(str(n), [int(v) for v in s]) for n, s in extra]
    seen, out = set(), []
    for name, state in found:
        key = tuple(state)
        if key not in seen:
            seen.add(key)
            out.append((name, state))
    return out


def initial_holds(scene, description, states_si) -> list[dict]:
    """The predicates of each state (SI) as an initial state, decided in ASP."""
    model = description.model
    facts = schema.scene_facts(model) + "".join(
        schema.state_facts(schema.term_initial(i), model, BodyState.from_params(s))
        for i, s in enumerate(states_si))
    symbols = asp.solve(asp.encoding_paths(DESCRIPTION_FILES, scene.logic), facts,
                        scene.consts)
    holds = holds_by_state(symbols)
    return [holds.get(schema.term_initial(i), {}) for i in range(len(states_si))]


def margin(result, state_int) -> float:
    """Range-scaled L-infinity distance from a state to the nearest limit or
    to the nearest state N-Bins refuses (cumulative strength <= 0).

    The distance to the refused region is exact for N-Bins: the least
    cumulative strength over a box is the sum of each parameter's least
    bin term, so it changes only where the box reaches a bin edge; the
    margin is the first such reach where that least sum is <= 0 (0 when the
    state itself is refused).
    """
    v = np.asarray(state_int, dtype=float)
    lim = _limits_int(result)
    width = lim[:, 1] - lim[:, 0]
    to_limit = float(np.min(np.minimum(v - lim[:, 0], lim[:, 1] - v) / width))
    if to_limit <= 0:
        return 0.0
    nb = np.asarray(result.n_bins, dtype=float)
    terms = [np.asarray(s, dtype=float) * n for s, n in zip(result.strengths, nb)]
    own = []
    events = []                 # (distance, parameter, bin reached)
    for f, e in enumerate(result.edges):
        e = np.asarray(e, dtype=float)
        k = int(np.searchsorted(e[1:-1], v[f], side="right"))
        own.append(k)
        for j in range(k + 1, len(e) - 1):      # edges above: bin j is entered
            events.append(((e[j] - v[f]) / width[f], f, j))
        for j in range(k, 0, -1):               # edges below: bin j-1 is entered
            events.append(((v[f] - e[j]) / width[f], f, j - 1))
    low = np.array([terms[f][own[f]] for f in range(len(terms))])
    if low.sum() <= 0:
        return 0.0
    for dist, f, j in sorted(events):
        if dist >= to_limit:
            break
        low[f] = min(low[f], terms[f][j])
        if low.sum() <= 0:
            return float(dist)
    return to_limit


@dataclass
class Candidate:
    name: str
    state_int: list
    allowed: bool
    matches_init: bool
    margin: float
    success: SuccessRate | None = None

    def as_json(self, unit_scale: int) -> dict:
        d = {"name": self.name, "state": {p: v / unit_scale for p, v in
                                          zip(PARAMETERS, self.state_int)},
             "allowed": self.allowed, "matches_init": self.matches_init,
             "margin": self.margin}
        if self.success is not None:
            s = self.success.as_json()
            d.update({k: s[k] for k in ("trials", "successes", "rate", "lower", "upper",
                                        "unusable")})
        return d


@dataclass
class RobustPick:
    """The robust sVal, how it was chosen, and both success rates."""

    pick: Candidate
    candidates: list
    sval: SuccessRate           # fresh trials (seed + 1)
    robust: SuccessRate         # fresh trials (seed + 1)
    trials: int
    seed: int
    unit_scale: int
    sval_int: list = field(default_factory=list)

    @property
    def robust_int(self) -> list:
        return list(self.pick.state_int)


def choose(cands: list[Candidate]) -> Candidate:
    """Highest Wilson lower bound; among those whose rate reaches that bound
    (level with the leader at 95 %), the largest margin; then the higher
    lower bound, then the earlier candidate."""
    usable = [c for c in cands if c.allowed and c.matches_init and c.success is not None]
    if not usable:
        raise InputError("no candidate state is allowed, inside the limits and matching "
                         "S_init")
    best = max(c.success.interval[0] for c in usable)
    level = [c for c in usable if c.success.rate >= best]
    return max(level, key=lambda c: (c.margin, c.success.interval[0],
                                     -usable.index(c)))


def pick_robust(scene, description, result, k: int = TRIALS, seed: int = 0, jobs: int = 1,
                extra=()) -> RobustPick:
    """Choose the robust sVal of ``result`` for ``scene`` (see the module doc)."""
    require_uncertainty(scene)
    check_match(scene, result)
    u = result.unit_scale
    named = candidates(result, extra=extra)
    ints = [s for _, s in named]
    si = np.array(ints, dtype=float) / u
    lim = _limits_int(result)
    inside = [bool(np.all((np.asarray(s) >= lim[:, 0]) & (np.asarray(s) <= lim[:, 1])))
              for s in ints]
    allowed = [bool(c) for c in conditions_batch(
        result, [dict(zip(result.parameters, s)) for s in ints])]
    s_init = description.s_init
    holds = initial_holds(scene, description, si)
    cands = [Candidate(name=n, state_int=s, allowed=a,
                       matches_init=i and all(h.get(a) == s_init.get(a)
                                              for a in MATCH_ASPECTS),
                       margin=margin(result, s))
             for (n, s), a, i, h in zip(named, allowed, inside, holds)]
    tried = [c for c in cands if c.allowed and c.matches_init]
    if not tried:
        raise InputError(f"{scene.path}: no candidate state is allowed, inside the limits "
                         "and matching S_init")
    rates = success_rates(scene, description, np.array([c.state_int for c in tried]) / u,
                          k, seed, jobs)
    for c, r in zip(tried, rates):
        c.success = r
    pick = choose(cands)
    sval_int = list(result.int_sval())
    fresh = success_rates(scene, description, np.array([sval_int, pick.state_int]) / u,
                          k, seed + 1, jobs)
    return RobustPick(pick=pick, candidates=cands, sval=fresh[0], robust=fresh[1],
                      trials=k, seed=seed, unit_scale=u, sval_int=sval_int)
