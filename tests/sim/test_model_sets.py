"""A sweep over a real model set, pybullet_data: its CI subset.

Every free-body model of pybullet_data (see benchmarks/model_sweep.py for
how the list is built from the files) is dropped on a 1.2 m x 1.2 m box
table and described by ``qsrsim describe`` in a child of its own, under
the machine's guard (3 GB of address space), with its peak memory measured
by ``os.wait4``.  Each must finish within the decomposition cap plus 30 s
and 2 GB, exit 0, or exit 2 with one line for a listed reason; no line of
a third-party parser reaches the output.

The CI subset is every SUBSET_STEP-th model of the list (20 models, 58 s
measured); it is marked slow, so CI's whole suite runs it and the fast
subset does not.  The full sweep (139 models, about 6 minutes; at most 10 % exit
2) is a benchmark: ``python benchmarks/model_sets.py`` writes
docs/model-sets.md.
"""

from __future__ import annotations

import model_sweep as ms
import pytest

#: the CI subset: models 0, SUBSET_STEP, 2 * SUBSET_STEP, ... (at most SUBSET_MAX)
SUBSET_STEP = 7
SUBSET_MAX = 20


@pytest.fixture(scope="module")
def all_models():
    found = ms.models()
    assert len(found) >= 60, [m.name for m in found]
    names = {m.name for m in found}
    # the list covers each kind of source the issue names
    assert "duck_vhacd.urdf" in names and "random_urdfs/019/019.urdf" in names
    assert any(n.startswith("objects/") for n in names)           # an object folder
    assert any(n.endswith(".obj (x0.015)") for n in names)         # an OBJ a URDF uses
    assert "teddy2_VHACD_CHs.obj (x1)" in names or any("teddy" in n for n in names)
    return found


@pytest.mark.slow
def test_ci_subset_of_pybullet_data(all_models, tmp_path):
    subset = all_models[::SUBSET_STEP][:SUBSET_MAX]
    outcomes, bad = ms.sweep(subset, tmp_path)
    assert not bad, "\n".join(bad)
    # the share of refusals is the full sweep's to meet (20 models are too
    # few for 10 %: this subset holds three of its eleven refusals)
    assert sum(o.code == 0 for o in outcomes) >= len(outcomes) - 3
