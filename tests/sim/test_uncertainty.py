"""Issue 13: the [uncertainty] scene table, domain randomisation in
sampling, uncertain physics in the simulator, and the Wilson interval."""

import math
import textwrap

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import MINIMAL_SCENE, SCENES
from hypothesis import given, settings
from hypothesis import strategies as st

from qsrsim.core.errors import SceneError
from qsrsim.core.stats import wilson_interval
from qsrsim.sample.sampling import label_dataset
from qsrsim.sample.uncertainty import TRIAL_FACTOR_TAG, add_noise, draw_factors, factor_names
from qsrsim.world.scene import FACTORS, Uncertainty, load_scene
from qsrsim.world.sim import Simulator

BASE = MINIMAL_SCENE


def scene_file(tmp_path, extra):
    p = tmp_path / "s.toml"
    p.write_text(textwrap.dedent(BASE) + textwrap.dedent(extra))
    return p


# ---------------------------------------------------------------- scene table

def test_uncertainty_table_is_read(tmp_path):
    s = load_scene(scene_file(tmp_path, """
        [uncertainty]
        mass = [0.8, 1.2]
        support_friction = [0.9, 0.9]
        [uncertainty.noise]
        x = 0.005
        wz = 0.1
        """))
    assert s.uncertainty == Uncertainty(factors={"mass": (0.8, 1.2),
                                                 "support_friction": (0.9, 0.9)},
                                        noise={"x": 0.005, "wz": 0.1})
    assert factor_names(s.uncertainty) == ("mass", "support_friction")
    assert load_scene(scene_file(tmp_path, "")).uncertainty is None


@pytest.mark.parametrize("extra, key, words", [
    ("[uncertainty]\nmass = [1.2, 0.8]\n", "uncertainty.mass", "lo <= hi"),
    ("[uncertainty]\nfriction = [-0.1, 1.3]\n", "uncertainty.friction", ">= 0"),
    ("[uncertainty]\nmass = [0.0, 1.3]\n", "uncertainty.mass", "> 0"),
    ("[uncertainty]\nrestitution = [0.5]\n", "uncertainty.restitution", "list of 2"),
    ("[uncertainty]\ndensity = [0.5, 1.0]\n", "uncertainty.density", "unknown key"),
    ("[uncertainty.noise]\nheight = 0.01\n", "uncertainty.noise.height",
     "unknown release parameter"),
    ("[uncertainty.noise]\nx = -0.01\n", "uncertainty.noise.x", ">= 0"),
    ("[uncertainty.noise]\nx = \"5 mm\"\n", "uncertainty.noise.x", "a number"),
    ("[uncertainty]\nnoise = 3\n", "uncertainty.noise", "a table"),
])
def test_bad_uncertainty_names_file_and_key(tmp_path, extra, key, words):
    path = scene_file(tmp_path, extra)
    with pytest.raises(SceneError) as exc:
        load_scene(path)
    assert exc.value.key == key and words in exc.value.problem
    assert str(path) in str(exc.value)


def test_bad_uncertainty_exits_2_with_one_line(tmp_path, cli):
    path = scene_file(tmp_path, "[uncertainty]\nfriction = [1.3, 0.7]\n")
    out = tmp_path / "d.parquet"
    out.write_bytes(b"keep me")
    r = cli("label", path, "-n", "10", "-o", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "uncertainty.friction" in lines[0] and str(path) in lines[0]
    assert "Traceback" not in r.stderr and out.read_bytes() == b"keep me"


# ---------------------------------------------------------------- drawing

UNC = Uncertainty(factors={"mass": (0.8, 1.2), "friction": (0.7, 1.3),
                           "restitution": (0.5, 1.5)},
                  noise={"x": 0.005, "yaw": 0.05})


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1),
       indices=st.lists(st.integers(0, 10 ** 6), min_size=1, max_size=20))
def test_factors_depend_only_on_seed_and_index(seed, indices):
    rows = draw_factors(UNC, seed, indices)
    assert rows.shape == (len(indices), 3)
    for k, i in enumerate(indices):         # alone, or among any others: the same row
        assert np.array_equal(rows[k], draw_factors(UNC, seed, [i])[0])
    lo = np.array([UNC.factors[f][0] for f in factor_names(UNC)])
    hi = np.array([UNC.factors[f][1] for f in factor_names(UNC)])
    assert np.all((rows >= lo) & (rows <= hi))
    trial = draw_factors(UNC, seed, indices, tag=TRIAL_FACTOR_TAG)
    assert not np.array_equal(rows, trial)  # trials do not reuse the training draws


def test_noise_has_the_stated_spread():
    state = np.arange(12, dtype=float)
    noisy = add_noise(state, UNC, 3, range(4000))
    assert np.array_equal(noisy[17], add_noise(state, UNC, 3, [17])[0])
    dev = noisy - state
    sd = dev.std(axis=0)
    assert abs(sd[0] - 0.005) < 0.0005 and abs(sd[5] - 0.05) < 0.005
    assert np.all(dev[:, [1, 2, 3, 4, 6, 7, 8, 9, 10, 11]] == 0)   # no noise given
    assert abs(dev[:, 0].mean()) < 0.0005


# ---------------------------------------------------------------- Wilson

def _wilson_by_hand(s, n, z=1.959963984540054):
    p = s / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@given(n=st.integers(1, 5000), frac=st.floats(0, 1))
def test_wilson_matches_the_formula(n, frac):
    s = int(round(frac * n))
    lo, hi = wilson_interval(s, n)
    want = _wilson_by_hand(s, n)
    assert lo == pytest.approx(max(0.0, want[0]), abs=1e-9)
    assert hi == pytest.approx(min(1.0, want[1]), abs=1e-9)
    assert lo <= s / n <= hi


def test_wilson_worked_values():
    z2 = 1.959963984540054 ** 2
    assert wilson_interval(200, 200)[0] == pytest.approx(200 / (200 + z2))  # 0.9812
    assert wilson_interval(0, 10)[1] == pytest.approx(z2 / (10 + z2))       # 0.2775
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


# ---------------------------------------------------------------- simulator

def test_set_physics_changes_a_release_and_restores_it_exactly(die_scene):
    slide = np.array([0.0, 0.0, 0.771, 0, 0, 0, 1.0, 0, 0, 0, 0, 0])  # sliding on the top
    with Simulator(die_scene) as fresh:
        ref = fresh.release(slide)
    with Simulator(die_scene) as sim:
        sim.set_physics({"friction": 0.5})
        slippery = sim.release(slide)
        sim.set_physics({"mass": 1.2})
        from qsrsim.world._pybullet import pb
        info = pb.getDynamicsInfo(sim.object1, -1, physicsClientId=sim.client)
        assert info[0] == pytest.approx(0.024) and info[1] == pytest.approx(0.6)
        assert info[2][0] == pytest.approx(1.2 * 0.02 * 0.04 ** 2 / 6)   # cube inertia x 1.2
        sim.set_physics(None)
        back = sim.release(slide)
        with pytest.raises(ValueError):
            sim.set_physics({"density": 2.0})
    # half the friction: the die slides about twice as far (v^2 / (2 mu g))
    assert slippery.final.position[0] > 1.6 * ref.final.position[0] > 0
    assert np.array_equal(back.final.position, ref.final.position)
    assert np.array_equal(back.final.orientation, ref.final.orientation)
    assert back.steps == ref.steps


def test_support_friction_scales_object2(die_scene):
    slide = np.array([0.0, 0.0, 0.771, 0, 0, 0, 1.0, 0, 0, 0, 0, 0])
    with Simulator(die_scene) as sim:
        ref = sim.release(slide)
        sim.set_physics({"support_friction": 0.5})
        low = sim.release(slide)
    assert low.final.position[0] > 1.6 * ref.final.position[0]


# ---------------------------------------------------------------- sampling

@pytest.fixture(scope="module")
def uncertain_die():
    return load_scene(SCENES / "die_table_uncertain.toml")


def test_sampling_stores_the_drawn_factors_whatever_jobs_and_chunks(tmp_path, uncertain_die):
    one = tmp_path / "one.parquet"
    label_dataset(uncertain_die, 60, 11, 1, one, progress=False)
    two = tmp_path / "two.parquet"
    label_dataset(uncertain_die, 25, 11, 2, two, progress=False)
    label_dataset(uncertain_die, 60, 11, 2, two, progress=False)   # extended: other chunks
    a, b = pq.read_table(one), pq.read_table(two)
    assert a.column_names[-2:] == ["mass_factor", "friction_factor"]
    assert a.to_pylist() == b.to_pylist()
    want = draw_factors(uncertain_die.uncertainty, 11, range(60))
    got = np.column_stack([a.column("mass_factor").to_numpy(),
                           a.column("friction_factor").to_numpy()])
    assert np.array_equal(got, want)
    assert len(set(got[:, 0])) == 60 and np.all((got[:, 1] >= 0.7) & (got[:, 1] <= 1.3))
    from qsrsim.sample.dataset import read_meta
    assert read_meta(one)["uncertainty"]["factors"]["mass"] == [0.8, 1.2]


def test_the_drawn_factors_reach_the_simulation(tmp_path, uncertain_die):
    """Each row's outcome is that of its state released with its factors."""
    out = tmp_path / "d.parquet"
    label_dataset(uncertain_die, 12, 5, 2, out, progress=False)
    rows = pq.read_table(out).to_pylist()
    from qsrsim import PARAMETERS
    with Simulator(uncertain_die) as sim:
        for row in rows[:6]:
            state = [row[p] for p in PARAMETERS]
            sim.set_physics({"mass": row["mass_factor"], "friction": row["friction_factor"]})
            assert sim.release(state).steps == row["steps"]
            sim.set_physics(None)
    plain = [sim_steps for sim_steps in _plain_steps(uncertain_die, rows)]
    assert plain != [r["steps"] for r in rows]     # the factors made a difference


def _plain_steps(scene, rows):
    from qsrsim import PARAMETERS
    with Simulator(scene) as sim:
        return [sim.release([r[p] for p in PARAMETERS]).steps for r in rows]


def test_factor_names_follow_the_contract():
    assert FACTORS == ("mass", "friction", "restitution", "support_friction")
