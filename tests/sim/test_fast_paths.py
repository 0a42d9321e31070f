"""The faster paths of the labelling (issue 16, fourth pass) give what the
plain paths give: the measurement table against the dicts, the contained
overlap against shapely's intersection, the example's world against a fresh
one."""

import math

import numpy as np
import pytest
import shapely
from helpers import model_for
from hypothesis import given, settings
from hypothesis import strategies as st

from qsrsim.core.errors import InputError
from qsrsim.describe import schema
from qsrsim.world.measure import (
    MEASURE_COLUMNS,
    BodyState,
    measure_batch,
    measure_table,
    row_measurement,
)
from qsrsim.world.sim import Simulator, close_spare, keep_spare, take_spare
from qsrsim.world.surfaces import xy_relations


def random_states(rng, n, far=False):
    reach = 3e6 if far else 0.7
    return [BodyState.from_params(np.concatenate([
        rng.uniform(-reach, reach, 2), rng.uniform(0, 1, 1), rng.uniform(-3.2, 3.2, 3),
        rng.uniform(-2, 2, 6)])) for _ in range(n)]


def test_measure_table_columns_are_the_dicts():
    model = model_for()
    states = random_states(np.random.default_rng(3), 200)
    table = measure_table(model, states)
    assert table.shape == (200, len(MEASURE_COLUMNS)) and table.dtype == np.int64
    assert [row_measurement(r) for r in table] == measure_batch(model, states)
    assert measure_table(model, []).shape == (0, len(MEASURE_COLUMNS))


def test_measured_rows_are_measured_values():
    model = model_for()
    states = random_states(np.random.default_rng(5), 300)
    table = measure_table(model, states)
    rows = schema.measured_rows(table, schema.term_final)
    want = [list(schema.measured_values(schema.term_final(k), m))
            for k, m in enumerate(measure_batch(model, states))]
    assert rows == want
    assert all(len(r) == 22 and all(isinstance(v, int) for v in r) for r in rows)


def test_measured_rows_refuse_the_first_row_out_of_range():
    model = model_for()
    rng = np.random.default_rng(8)
    states = random_states(rng, 5) + random_states(rng, 1, far=True) + random_states(rng, 2)
    table = measure_table(model, states)
    with pytest.raises(InputError) as got:
        schema.measured_rows(table, schema.term_initial)
    with pytest.raises(InputError) as one:
        schema.measured_values(schema.term_initial(5), row_measurement(table[5]))
    assert str(got.value) == str(one.value)
    assert "initial(5)" in str(got.value)


@given(st.floats(-0.8, 0.8), st.floats(-0.5, 0.5), st.floats(-math.pi, math.pi),
       st.floats(0.005, 0.3))
@settings(max_examples=80, deadline=None)
def test_overlap_of_contained_and_crossing_hulls_is_the_intersection(x, y, yaw, half):
    """Inside the table's hull, across its edge and outside it: the overlap
    equals shapely's own intersection area (to rounding)."""
    table = shapely.box(-0.5, -0.3, 0.5, 0.3)
    c, s = math.cos(yaw), math.sin(yaw)
    square = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    pts = square @ np.array([[c, s], [-s, c]]) + [x, y]
    got = xy_relations(pts[None], table)[0]
    hull = shapely.MultiPoint(pts).convex_hull
    assert got[2] == pytest.approx(hull.intersection(table).area, abs=1e-15)
    assert got[0] == pytest.approx(hull.area, abs=1e-15)


def test_the_example_world_is_handed_to_the_first_chunk(die_scene):
    from qsrsim.describe.example import describe
    close_spare()
    describe(die_scene)
    sim = take_spare(die_scene)
    assert sim is not None and sim.client is not None and sim.updated
    assert take_spare(die_scene) is None        # handed over once
    rng = np.random.default_rng(2)
    states = [np.array([rng.uniform(-0.4, 0.4), rng.uniform(-0.2, 0.2), 0.85,
                        *rng.uniform(-0.3, 0.3, 3), *rng.uniform(-0.5, 0.5, 6)])
              for _ in range(6)]
    try:
        with Simulator(die_scene) as fresh:
            for s in states:
                a, b = sim.release(s), fresh.release(s)
                assert a.steps == b.steps
                assert np.array_equal(a.final.position, b.final.position)
                assert np.array_equal(a.final.orientation, b.final.orientation)
    finally:
        sim.close()


def test_no_spare_world_for_another_scene_or_with_clutter(die_scene):
    import dataclasses
    other = dataclasses.replace(die_scene, name="other")
    with Simulator(die_scene, updated=False) as sim:
        assert keep_spare(sim)
        assert take_spare(other) is None        # not this scene's world
        assert take_spare(die_scene) is sim
    cluttered = dataclasses.replace(die_scene, clutter=(die_scene.object2,))
    with Simulator(cluttered, updated=False) as sim:
        assert not keep_spare(sim)              # the example's world lacks the clutter
    close_spare()


def test_a_label_run_builds_one_world_in_process(die_scene, tmp_path, monkeypatch):
    from qsrsim.sample import sampling
    from qsrsim.sample.worker import close_worker_scenes
    built = []
    init = Simulator.__init__

    def counting(self, *a, **k):
        built.append(1)
        init(self, *a, **k)
    monkeypatch.setattr(Simulator, "__init__", counting)
    close_worker_scenes()
    res = sampling.label_dataset(die_scene, 30, 0, 1, tmp_path / "d.parquet", progress=False)
    assert res.desired + res.undesired == 30
    assert len(built) == 1      # the example's world labelled the chunks too


def _has_spare(scene):
    import os
    sim = take_spare(scene)
    found = sim is not None and sim.client is not None
    if sim is not None:
        sim.close()
    return os.getpid(), found


def test_forked_workers_inherit_the_spare_world_and_the_parent_drops_it(die_scene):
    import os

    from qsrsim.core.executor import LocalExecutor
    from qsrsim.describe.example import describe
    close_spare()
    describe(die_scene)                       # keeps the example's world
    with LocalExecutor(2) as ex:
        got = list(ex.map_unordered(_has_spare, [die_scene] * 2))
        assert take_spare(die_scene) is None  # the parent closed its copy
    assert all(pid != os.getpid() for pid, _ in got)
    assert any(found for _, found in got)     # a worker took its inherited copy
