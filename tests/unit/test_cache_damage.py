"""Damaged cache entries and results files: an entry that is truncated,
of another version or not readable is computed again with one warning
line, never trusted; a results pair whose content hash does not match is
refused (exit 2), one without a hash is read as before.

Real files throughout: results written by ``write_fitted_model``, the
grammar of the ``pddl`` package analysed by lark, ``pair.json`` files
read by the functions ``qsrsim plan`` and ``qsrsim campaign`` use."""

from __future__ import annotations

import json
import warnings
from dataclasses import asdict

import pytest
from helpers import LIM, ROOT, synthetic

import qsrsim
from qsrsim import PARAMETERS
from qsrsim.allow import pddl_grammar
from qsrsim.core.errors import CacheWarning, InputError
from qsrsim.core.params import UNIT_SCALE
from qsrsim.learn.nbins import NBinsClassifier
from qsrsim.learn.result_files import HASH_KEY, read_results, results_hash, write_fitted_model
from qsrsim.pipeline import campaign
from qsrsim.pipeline.plan import pair_in_world

#: a PDDL domain the grammar parses
DOMAIN = (ROOT / "scenes" / "release.pddl").read_text()


@pytest.fixture(scope="module")
def model():
    X, y = synthetic()
    return NBinsClassifier(limits=LIM * UNIT_SCALE).fit(X * UNIT_SCALE, y)


def _write(model, folder):
    lp = folder / "nbins.lp"
    return write_fitted_model(model, PARAMETERS, "release", "die", "table", lp), lp


def _cache_warnings(caught) -> list[str]:
    return [str(w.message) for w in caught if issubclass(w.category, CacheWarning)]


# ------------------------------------------------------------ results files

def test_results_round_trip_with_a_content_hash_of_both_files(model, tmp_path):
    result, lp = _write(model, tmp_path)
    js = lp.with_suffix(".json")
    doc = json.loads(js.read_text())
    assert list(doc)[-1] == HASH_KEY                  # one key added, at the end
    assert doc[HASH_KEY] == results_hash(lp.read_bytes(), doc)
    # the .lp file is the facts alone, byte for byte what to_asp gives
    assert lp.read_bytes() == result.to_asp().encode()
    assert read_results(lp) == result and read_results(js) == result


@pytest.mark.parametrize("which", ["lp", "json"])
def test_an_edited_file_of_the_pair_is_refused_naming_it(model, tmp_path, which):
    _, lp = _write(model, tmp_path)
    js = lp.with_suffix(".json")
    if which == "lp":           # one fact's number changed: still valid ASP
        text = lp.read_text()
        lp.write_text(text.replace("nbins_model(release,die,table).",
                                   "nbins_model(release,die,table).  "))
    else:                       # one SI value changed: still a valid results file
        doc = json.loads(js.read_text())
        doc["sval"][0] += 0.001
        js.write_text(json.dumps(doc, indent=1) + "\n")
    with pytest.raises(InputError) as err:
        read_results(lp)
    line = str(err.value)
    assert "\n" not in line and str(js) in line and "content hash does not match" in line
    assert "nbins.lp" in line


def test_results_without_a_hash_are_read_as_before(model, tmp_path):
    result, lp = _write(model, tmp_path)
    js = lp.with_suffix(".json")
    doc = json.loads(js.read_text())
    del doc[HASH_KEY]
    js.write_text(json.dumps(doc, indent=1) + "\n")     # as qsrsim wrote them before
    lp.write_text(lp.read_text() + "% a note added by hand\n")
    assert read_results(js) == result


def test_a_missing_lp_beside_a_hashed_json_is_refused(model, tmp_path):
    _, lp = _write(model, tmp_path)
    lp.unlink()
    with pytest.raises(InputError, match="nbins.lp: cannot read it to check the content hash"):
        read_results(lp.with_suffix(".json"))


# ------------------------------------------------------------- grammar cache

def _build_grammar(monkeypatch, tmp_path):
    """The pddl grammar built afresh (as a new process would) with its cache
    under ``tmp_path``; the warnings it gave."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    pddl_grammar._grammar.cache_clear()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            assert pddl_grammar.parse_domain_text(DOMAIN).actions
    finally:
        pddl_grammar._grammar.cache_clear()
    return _cache_warnings(caught)


def test_grammar_cache_damaged_or_of_another_lark_is_rebuilt_with_one_warning(
        monkeypatch, tmp_path):
    cache = tmp_path / "qsrsim" / "pddl-grammar.lark"
    assert _build_grammar(monkeypatch, tmp_path) == []          # none yet: written
    good = cache.read_bytes()
    assert _build_grammar(monkeypatch, tmp_path) == []          # used as it is
    assert cache.read_bytes() == good                           # and not rewritten
    cases = {"truncated": good[:len(good) // 2],
             "another lark": b"0" * 64 + good[good.index(b"\n"):],
             "not a cache": b"\x00garbage\n"}
    for what, data in cases.items():
        cache.write_bytes(data)
        said = _build_grammar(monkeypatch, tmp_path)
        assert len(said) == 1, (what, said)
        assert str(cache) in said[0] and "analysed the grammar again" in said[0], said
        assert _build_grammar(monkeypatch, tmp_path) == [], what     # rewritten, whole


def test_grammar_cache_that_cannot_be_read_is_not_used(monkeypatch, tmp_path):
    cache = tmp_path / "qsrsim" / "pddl-grammar.lark"
    cache.parent.mkdir(parents=True)
    cache.mkdir()                       # a folder where the file should be
    said = _build_grammar(monkeypatch, tmp_path)
    assert len(said) == 1 and "damaged or not readable" in said[0], said


# -------------------------------------------------- the pair caches (pair.json)

class _Task:
    """What the plan's pair key reads of a task: its digest."""
    digest = "d" * 64


def _plan_pair(model, folder):
    key = pair_in_world._pair_key(_Task(), "abc", "die", 3, 0.9, 0)
    kn = pair_in_world.PairKnowledge(world="abc", object1="die", object2="table",
                                     allowed=False, reason="refused", key=key)
    folder.mkdir()
    _write(model, folder)
    (folder / "pair.json").write_text(json.dumps(asdict(kn), indent=1) + "\n")
    return folder / "pair.json", key


def _learnt(cached, key):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        kn = pair_in_world._learnt_before(cached, key)
    return kn, _cache_warnings(caught)


def test_plan_pair_cache_reused_only_when_whole_and_of_this_version(model, tmp_path):
    cached, key = _plan_pair(model, tmp_path / "pair")
    kn, said = _learnt(cached, key)
    assert kn is not None and kn.key == key and said == []
    # another budget: another key, learnt again without a word
    assert _learnt(cached, {**key, "budget": 4}) == (None, [])
    good = cached.read_text()
    damaged = {"truncated": good[:len(good) // 2], "not a table": "[1, 2]",
               "deeply nested": "[" * 100_000, "fields missing": json.dumps({"key": key})}
    for what, text in damaged.items():
        cached.write_text(text)
        kn, said = _learnt(cached, key)
        assert kn is None and len(said) == 1, (what, said)
        assert str(cached) in said[0] and "learnt again" in said[0], said
    # another version: not reused, and the pair's files are all labelled anew
    cached.write_text(good.replace(f'"version": "{qsrsim.__version__}"', '"version": "0.0.1"'))
    assert _learnt(cached, key) == (None, [])
    dataset = cached.parent / "dataset.parquet"
    assert pair_in_world._old_version(cached, dataset) == "0.0.1"
    cached.write_text(good)
    assert pair_in_world._old_version(cached, dataset) is None
    lp = cached.parent / "nbins.lp"
    lp.write_text(lp.read_text().replace("nbins_model", "nbins_modell"))
    kn, said = _learnt(cached, key)
    assert kn is None and len(said) == 1 and "content hash" in said[0], said


def test_campaign_pair_cache_reused_only_when_whole_and_of_this_version(model, tmp_path):
    folder = tmp_path / "release-die-table"
    folder.mkdir()
    _write(model, folder)
    version, vocabulary = qsrsim.__version__, "v" * 64
    ident = {"scene_hash": "s" * 64, "n": 10, "seed": 0, "version": version,
             "vocabulary_hash": vocabulary}
    outcome = campaign.PairOutcome(
        pair=folder.name, scene="die_table.toml", **ident, s_init="", s_goal="", desired=5,
        undesired=5, unusable=0, sval_label=1, sval_allowed=True, safety=None, seconds=1.0)
    marker = folder / "pair.json"
    marker.write_text(json.dumps(asdict(outcome), indent=1) + "\n")

    def finished(ident):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            done = campaign._finished(folder, ident)
        return done, _cache_warnings(caught)

    assert finished(ident) == (outcome, [])
    assert finished({**ident, "n": 20}) == (None, [])          # another n: run again
    good = marker.read_text()
    assert campaign._old_version(folder) is None
    marker.write_text(good.replace(f'"version": "{version}"', '"version": "0.0.1"'))
    assert finished(ident) == (None, [])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert campaign._old_version(folder) == "0.0.1"     # run again from the start
    said = _cache_warnings(caught)
    assert len(said) == 1 and "run by qsrsim 0.0.1" in said[0], said
    for text in (good[:40], "[" * 100_000, "{}"):
        marker.write_text(text)
        done, said = finished(ident)
        assert done is None and len(said) == 1 and "run again" in said[0], said
    marker.write_text(good)
    js = folder / "nbins.json"
    doc = json.loads(js.read_text())
    doc["worst"][0] += 0.001
    js.write_text(json.dumps(doc, indent=1) + "\n")
    done, said = finished(ident)
    assert done is None and len(said) == 1 and "content hash" in said[0], said
