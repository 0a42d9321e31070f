"""Certify the safe default inside its candidate region.

The box model of :mod:`qsrsim.learn.safe` tiles the step-2 limits with
boxes.  The certification splits a budget in three stages
(:mod:`~qsrsim.learn.certify.budget`), each with releases of its own, and
:func:`~qsrsim.learn.certify.procedure.explore_and_certify` runs them:

1. *Exploration* (round 1 over the limits, round 2 only inside the boxes
   that could be safe: :mod:`~qsrsim.learn.certify.exploration`)
   *proposes* the candidate region, an ordered list of boxes
   (:mod:`~qsrsim.learn.certify.proposal`): by default the level sets of
   a boosted model's score cut into boxes
   (:mod:`~qsrsim.learn.certify.boosted`), else a family of trees
   (:mod:`~qsrsim.learn.certify.trees`, planned by
   :mod:`~qsrsim.learn.certify.planning` with the prior of
   :mod:`~qsrsim.learn.certify.prior`, peeled by
   :mod:`~qsrsim.learn.certify.peel`).  Nothing of the certification is
   seen.
2. *Certification* draws releases from the same sampler conditioned on the
   candidate region by rejection (:mod:`~qsrsim.learn.certify.region`:
   candidates whose rounded integer features fall in a candidate box are
   kept, exactly as ``logic/safe_boxes.lp`` decides it), simulates them
   and counts, per box, how many landed desired.
3. *The test* (:mod:`~qsrsim.learn.certify.verdict`): the hypotheses "the
   union of the first k candidate boxes has precision below the target"
   are tested in the proposal's order, from the first prefix that the
   exploration predicts can pass, each with the exact one-sided
   Clopper-Pearson lower bound at level ``alpha``
   (:mod:`~qsrsim.learn.certify.bounds`).  The certified region is the
   last prefix rejected before the first that is not.  Nested hypotheses
   tested in a fixed order need no multiplicity correction, so the
   family-wise error is at most ``alpha``: with probability at least
   1 - alpha the certified region's precision under the sampler
   (P(desired | allowed)) is at least the target.

Every state here is in integer units (mm, mrad, mm/s, mrad/s), the
features those of :meth:`SafeBoxes.features`.  This package's namespace
gathers the names of its modules.
"""

from qsrsim.core.stats import ALPHA, cp_lower, cp_upper
from qsrsim.learn.certify.boosted import (
    BOOST_BOXES,
    BOOST_L2,
    BOOST_LEAVES,
    BOOST_MIN_DRAWS,
    BOOST_MIN_ROWS,
    BOOST_RATE,
    BOOST_ROUNDS,
    START_SHARE,
    propose_boosted,
)
from qsrsim.learn.certify.bounds import draws_needed, max_failures
from qsrsim.learn.certify.budget import Stages, plan_stages
from qsrsim.learn.certify.exploration import (
    FAILURE_WEIGHTS,
    FeatureCache,
    honest_rows,
    honest_split,
    straddle_region,
    tree_family,
)
from qsrsim.learn.certify.peel import PEEL, order_pieces, peel_region
from qsrsim.learn.certify.planning import (
    PLAN_GAIN,
    PLAN_HOPE,
    PLAN_MAX_BOXES,
    PLAN_SIMS,
    extend_region,
    plan_prefix,
    predicted_pass,
    start_prefix,
)
from qsrsim.learn.certify.prior import (
    PRIOR_MAX_STRENGTH,
    PRIOR_MIN_BOXES,
    box_prior,
    fit_beta_binomial,
    grown_pure,
)
from qsrsim.learn.certify.procedure import (
    STREAM_CERTIFY,
    STREAM_EXPLORE,
    STREAM_MASS,
    Batch,
    OneOutcome,
    Outcome,
    Releases,
    StageSeeds,
    explore_and_certify,
    in_memory,
    region_sampler,
    usable_ints,
)
from qsrsim.learn.certify.proposal import PROPOSERS, propose
from qsrsim.learn.certify.region import (
    BLOCK,
    MAX_CANDIDATES,
    MC_DRAWS,
    Region,
    block_seed,
    box_mass,
    draw_in_region,
    region_digest,
)
from qsrsim.learn.certify.trees import propose_trees
from qsrsim.learn.certify.verdict import (
    best_lower,
    certify_boxes,
    fixed_sequence,
    nothing_certified_line,
    passing_tests,
)

__all__ = ["ALPHA", "cp_lower", "cp_upper", "draws_needed", "max_failures",
           "Stages", "plan_stages",
           "Region", "region_digest", "box_mass", "draw_in_region", "block_seed",
           "MC_DRAWS", "BLOCK", "MAX_CANDIDATES",
           "fit_beta_binomial", "box_prior", "grown_pure", "PRIOR_MAX_STRENGTH",
           "PRIOR_MIN_BOXES",
           "plan_prefix", "predicted_pass", "extend_region", "start_prefix",
           "PLAN_SIMS", "PLAN_HOPE", "PLAN_GAIN", "PLAN_MAX_BOXES",
           "honest_split", "honest_rows", "FeatureCache", "FAILURE_WEIGHTS", "tree_family",
           "straddle_region",
           "PROPOSERS", "propose", "propose_trees", "propose_boosted",
           "BOOST_ROUNDS", "BOOST_LEAVES", "BOOST_RATE", "BOOST_MIN_ROWS", "BOOST_L2",
           "BOOST_BOXES", "BOOST_MIN_DRAWS", "START_SHARE",
           "PEEL", "peel_region", "order_pieces",
           "fixed_sequence", "passing_tests", "certify_boxes", "best_lower",
           "nothing_certified_line",
           "STREAM_EXPLORE", "STREAM_CERTIFY", "STREAM_MASS", "StageSeeds", "Batch",
           "Releases", "OneOutcome", "Outcome", "in_memory", "region_sampler", "usable_ints",
           "explore_and_certify"]
