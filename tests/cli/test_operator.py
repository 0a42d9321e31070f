"""Step 4, PDDL side: ``qsrsim operator`` and ``qsrsim.allow.pddl``.

Everything goes through the real ``pddl`` parser and the real pyperplan
planner (library and command line).
"""

from __future__ import annotations

import logging
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT, TESTS
from hypothesis import given, settings
from hypothesis import strategies as st
from pddl.logic.base import And
from pddl.logic.predicates import Predicate
from pddl.parser.domain import DomainParser
from pddl.parser.problem import ProblemParser

from qsrsim.allow.pddl import add_allowed, add_allowed_file, add_init_facts, edit_domain
from qsrsim.core.errors import CacheWarning, InputError

DOMAIN = ROOT / "scenes" / "release.pddl"
PROBLEM = ROOT / "scenes" / "release_problem.pddl"
DATA = TESTS / "data" / "pddl"
VARIANTS = DATA / "variants.pddl"
TWO_SURFACES = DATA / "two_surfaces_problem.pddl"
PYTHON = sys.executable
PYPERPLAN = Path(sys.executable).with_name("pyperplan")

pyperplan_planner = pytest.importorskip("pyperplan.planner")
from pyperplan.pddl.parser import Parser as PyperplanParser  # noqa: E402
from pyperplan.search import breadth_first_search  # noqa: E402

# ---------------------------------------------------------------- helpers

def action_of(domain_text: str, name: str):
    dom = DomainParser()(domain_text)
    return next(a for a in dom.actions if a.name == name)


def conjuncts(action) -> list:
    pre = action.precondition
    return list(pre.operands) if isinstance(pre, And) else [pre]


def allowed_literals(action, predicate: str = "allowed") -> list[tuple[str, ...]]:
    return [tuple("?" + t.name for t in c.terms) for c in conjuncts(action)
            if isinstance(c, Predicate) and c.name == predicate]


def plan(domain: Path, problem: Path) -> list[str] | None:
    """Solve with pyperplan (breadth-first, no heuristic): operator names."""
    logging.disable(logging.INFO)
    try:
        found = pyperplan_planner.search_plan(str(domain), str(problem),
                                              breadth_first_search, None)
    finally:
        logging.disable(logging.NOTSET)
    return None if found is None else [op.name for op in found]


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.run([PYTHON, "-m", "qsrsim", "operator", *args],
                          capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=60)


@pytest.fixture
def allowed_domain(tmp_path) -> Path:
    out = tmp_path / "release_allowed.pddl"
    add_allowed_file(DOMAIN, "release", out)
    return out


def write_problem(tmp_path: Path, source: Path, facts, name: str) -> Path:
    out = tmp_path / name
    out.write_text(add_init_facts(source.read_text(), facts))
    return out


# ---------------------------------------------------------------- domain

def test_output_parses_and_release_has_allowed(allowed_domain):
    text = allowed_domain.read_text()
    dom = DomainParser()(text)
    decl = [p for p in dom.predicates if p.name == "allowed"]
    assert len(decl) == 1
    assert [sorted(t.type_tags) for t in decl[0].terms] == [["movable"], ["surface"]]
    release = action_of(text, "release")
    params = tuple("?" + v.name for v in release.parameters)
    assert allowed_literals(release) == [params[:2]]
    # the old conjuncts are still there
    names = [c.name for c in conjuncts(release)]
    assert names == ["holding", "above", "allowed"]
    # pyperplan reads the domain too
    PyperplanParser(str(allowed_domain)).parse_domain()


def test_rest_of_domain_is_kept_verbatim(allowed_domain):
    before = DOMAIN.read_text()
    after = allowed_domain.read_text()
    # exactly two insertions, everything else (comments, layout) byte for byte
    assert after.count("\n    (allowed ?o - movable ?s - surface)") == 1
    assert after.count(" (allowed ?o ?s)") == 1
    assert after.replace("\n    (allowed ?o - movable ?s - surface)", "") \
                .replace(" (allowed ?o ?s)", "") == before
    other = {a.name: a for a in DomainParser()(before).actions}
    for a in DomainParser()(after).actions:
        if a.name != "release":
            assert a == other[a.name]


def test_idempotent(allowed_domain):
    once = allowed_domain.read_text()
    edit = edit_domain(once, "release")
    assert edit.text == once
    assert edit.declaration is None and edit.literal is None
    assert not edit.changed
    assert add_allowed(add_allowed(DOMAIN.read_text(), "release"), "release") == once


def test_single_literal_and_empty_preconditions_become_conjunctions():
    text = VARIANTS.read_text()
    text = add_allowed(text, "release-single")
    text = add_allowed(text, "release-empty")
    for name in ("release-single", "release-empty"):
        assert allowed_literals(action_of(text, name)) == [("?o", "?s")]
    # (pddl reads a one-conjunct (and ...) as its conjunct, so look at the text)
    assert ":precondition (and (holding ?o) (allowed ?o ?s))" in text
    assert ":precondition (and (allowed ?o ?s))" in text
    assert [c.name for c in conjuncts(action_of(text, "release-single"))] == \
        ["holding", "allowed"]
    # declared once, even though two actions use it
    assert text.count("(allowed ?o - movable ?s - surface)") == 1
    # a second pass changes nothing
    assert add_allowed(add_allowed(text, "release-single"), "release-empty") == text


def test_named_params_and_subtype_reuse_the_declaration(tmp_path):
    text = add_allowed(VARIANTS.read_text(), "release-single")
    text = add_allowed(text, "robot-release", params=("?o", "s"))
    text = add_allowed(text, "release-empty")  # pyperplan cannot read "()"
    act = action_of(text, "robot-release")
    assert allowed_literals(act) == [("?o", "?s")]
    # robot-release's precondition is multi-line with comments: kept
    assert "; held" in text and "; over the surface" in text
    # everything the planner needs: pyperplan reads the edited domain
    out = tmp_path / "variants.pddl"
    out.write_text(text)
    PyperplanParser(str(out)).parse_domain()


def test_declaration_typed_from_named_params():
    text = add_allowed(VARIANTS.read_text(), "robot-release",
                       predicate="safe-drop", params=["?r", "?o"])
    assert "(safe-drop ?r - robot ?o - die)" in text
    assert allowed_literals(action_of(text, "robot-release"), "safe-drop") == [("?r", "?o")]


def test_untyped_domain_and_disjunctive_precondition():
    text = """(define (domain plain)
  (:requirements :strips :disjunctive-preconditions)
  (:predicates (holding ?o) (above ?o ?s) (on ?o ?s))
  (:action release :parameters (?o ?s)
    :precondition (or (holding ?o) (above ?o ?s))
    :effect (on ?o ?s)))"""
    out = add_allowed(text, "release")
    assert "(:predicates (holding ?o) (above ?o ?s) (on ?o ?s) (allowed ?o ?s))" in out
    assert "(and (or (holding ?o) (above ?o ?s)) (allowed ?o ?s))" in out
    assert allowed_literals(action_of(out, "release")) == [("?o", "?s")]


def test_domain_without_predicates_section_gets_one():
    text = """(define (domain bare)
  (:requirements :strips)
  (:action release :parameters (?o ?s) :precondition () :effect ()))"""
    out = add_allowed(text, "release")
    dom = DomainParser()(out)
    assert [p.name for p in dom.predicates] == ["allowed"]
    assert allowed_literals(action_of(out, "release")) == [("?o", "?s")]


def test_bad_inputs_raise_input_error():
    text = VARIANTS.read_text()
    with pytest.raises(InputError, match="no such action"):
        add_allowed(text, "throw")
    with pytest.raises(InputError, match="has 1 parameter"):
        add_allowed(text, "wave")
    with pytest.raises(InputError, match=r"no parameter \?x"):
        add_allowed(text, "robot-release", params=("?o", "?x"))
    with pytest.raises(InputError, match="does not fit"):
        # allowed declared over (movable, surface); a robot is not movable
        add_allowed(add_allowed(text, "release-single"), "robot-release",
                    params=("?r", "?s"))
    with pytest.raises(InputError, match="already declared with 1"):
        add_allowed(text, "release-single", predicate="holding")
    with pytest.raises(InputError, match="not a usable PDDL predicate name"):
        add_allowed(text, "release-single", predicate="not")
    with pytest.raises(InputError, match="no :precondition"):
        add_allowed(text.replace(":precondition (holding ?o)", ""), "release-single")


# ---------------------------------------------------------------- problem

def test_add_init_facts():
    text = PROBLEM.read_text()
    out = add_init_facts(text, [("allowed", "die", "table")])
    prob = ProblemParser()(out)
    atoms = {(p.name, *(str(t) for t in p.terms)) for p in prob.init}
    assert ("allowed", "die", "table") in atoms
    assert add_init_facts(out, [("allowed", "die", "table")]) == out
    assert add_init_facts(text, []) == text
    assert out.count(";") == text.count(";")
    with pytest.raises(InputError, match="not an object of the problem"):
        add_init_facts(text, [("allowed", "die", "basket")])
    with pytest.raises(InputError, match="non-empty tuple"):
        add_init_facts(text, ["allowed die table"])
    with pytest.raises(InputError, match="not a PDDL problem"):
        add_init_facts("(define (problem x)", [("allowed", "die", "table")])


# ---------------------------------------------------------------- planning

def test_control_original_domain_plans_release():
    assert plan(DOMAIN, PROBLEM) == ["(move-above die table)", "(release die table)"]


def test_allowed_fact_lets_pyperplan_release(tmp_path, allowed_domain):
    problem = write_problem(tmp_path, PROBLEM, [("allowed", "die", "table")], "p.pddl")
    assert plan(allowed_domain, problem) == [
        "(move-above die table)", "(release die table)"]


def test_without_allowed_fact_there_is_no_plan(allowed_domain):
    assert plan(allowed_domain, PROBLEM) is None


def test_allowed_only_elsewhere_is_no_plan(tmp_path, allowed_domain):
    basket_only = write_problem(tmp_path, TWO_SURFACES,
                                [("allowed", "die", "basket")], "basket.pddl")
    assert plan(allowed_domain, basket_only) is None
    both = write_problem(tmp_path, TWO_SURFACES,
                         [("allowed", "die", "basket"), ("allowed", "die", "table")],
                         "both.pddl")
    found = plan(allowed_domain, both)
    assert found is not None and found[-1] == "(release die table)"
    assert "(pick-up die basket)" in found


def test_pyperplan_cli_solves_and_reports_no_solution(tmp_path, allowed_domain):
    problem = write_problem(tmp_path, PROBLEM, [("allowed", "die", "table")], "p.pddl")
    ok = subprocess.run([str(PYPERPLAN), str(allowed_domain), str(problem)],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    soln = Path(str(problem) + ".soln").read_text()
    assert "(release die table)" in soln
    none = subprocess.run([str(PYPERPLAN), str(allowed_domain), str(PROBLEM)],
                          capture_output=True, text=True, timeout=60,
                          cwd=tmp_path)
    assert "No solution could be found" in none.stdout + none.stderr
    assert not Path(str(PROBLEM) + ".soln").exists()


# ---------------------------------------------------------------- CLI

def test_cli_writes_out_and_reports(tmp_path):
    out = tmp_path / "sub" / "release_allowed.pddl"
    before = DOMAIN.read_bytes()
    r = cli(str(DOMAIN), "--action", "release", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "(allowed ?o - movable ?s - surface)" in r.stdout
    assert "(allowed ?o ?s)" in r.stdout
    assert DOMAIN.read_bytes() == before
    assert allowed_literals(action_of(out.read_text(), "release")) == [("?o", "?s")]
    assert [p.name for p in tmp_path.joinpath("sub").iterdir()] == [out.name]
    again = cli(str(out), "-o", str(out), "--params", "o,s")
    assert again.returncode == 0, again.stderr
    assert "already" in again.stdout
    assert out.read_text() == add_allowed(before.decode(), "release")


def test_cli_in_place_when_out_is_domain(tmp_path):
    dom = tmp_path / "d.pddl"
    dom.write_text(DOMAIN.read_text())
    r = cli(str(dom), "-o", str(dom))
    assert r.returncode == 0, r.stderr
    assert "(allowed ?o ?s)" in dom.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.pddl"]


@pytest.mark.parametrize("make, args, words", [
    (lambda d: d.write_text("(define (domain broken)\n  (:action"), [],
     ["not a PDDL domain"]),
    (lambda d: d.write_text(DOMAIN.read_text()), ["--action", "throw"],
     ["throw", "no such action"]),
    (lambda d: d.write_text(VARIANTS.read_text()), ["--action", "wave"],
     ["wave", "has 1 parameter"]),
    (lambda d: d.write_text(DOMAIN.read_text()), ["--params", "?o,?x"],
     ["release", "no parameter ?x"]),
    (lambda d: d.write_text(DOMAIN.read_text()), ["--params", "?o"],
     ["--params"]),
    (lambda d: None, [], ["no such PDDL domain file"]),
])
def test_cli_bad_input_exit_2_one_line_out_untouched(tmp_path, make, args, words):
    dom = tmp_path / "in.pddl"
    make(dom)
    out = tmp_path / "out.pddl"
    out.write_text("keep me\n")
    r = cli(str(dom), "-o", str(out), *args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert lines[0].startswith("qsrsim operator: error:")
    for w in words:
        assert w in lines[0]
    if words != ["--params"]:
        assert str(dom) in lines[0]  # names the file
    assert out.read_text() == "keep me\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        {"out.pddl"} | ({"in.pddl"} if dom.exists() else set()))


# ---------------------------------------------- the grammar built once

def _pddl_files() -> list[Path]:
    return sorted((ROOT / "scenes").glob("*.pddl")) + sorted(DATA.glob("*.pddl"))


@pytest.mark.parametrize("path", _pddl_files(), ids=lambda p: p.name)
def test_parse_with_one_grammar_equals_pddl_parsers(path):
    """``allow.pddl`` builds the pddl grammar once and gives each text a
    fresh transformer: the result is what pddl's own parser classes give,
    and a second text does not see what the first declared."""
    from qsrsim.allow.pddl_grammar import parse_domain_text, parse_problem_text
    text = path.read_text()
    kind = "domain" if "(domain " in text.split("(:")[0] else "problem"
    ours, theirs = ((parse_domain_text, DomainParser()) if kind == "domain"
                    else (parse_problem_text, ProblemParser()))
    try:
        expected = theirs(text)
    except Exception:
        with pytest.raises(Exception):  # noqa: B017 - lark and pddl raise many kinds
            ours(text)
        return
    assert ours(text) == expected
    assert ours(text) == expected          # the same again: no state kept


def test_one_grammar_keeps_no_constants_between_domains():
    from qsrsim.allow.pddl_grammar import parse_domain_text
    with_constant = """(define (domain a) (:requirements :strips :typing)
      (:types thing) (:constants c - thing) (:predicates (p ?x - thing))
      (:action go :parameters (?x - thing) :precondition (p c) :effect (not (p ?x))))"""
    without = with_constant.replace("(:constants c - thing) ", "")
    assert {str(c) for c in parse_domain_text(with_constant).constants} == {"c"}
    # lark and pddl raise many kinds of exception (hence noqa: B017)
    with pytest.raises(Exception):  # noqa: B017
        DomainParser()(without)               # pddl refuses the undeclared constant
    with pytest.raises(Exception):  # noqa: B017
        parse_domain_text(without)            # and so do we, after the first domain


def test_the_grammar_cache_is_written_read_back_and_survives_damage(tmp_path, monkeypatch):
    """Lark's analysis of the grammar is kept under $XDG_CACHE_HOME/qsrsim;
    a grammar loaded from it parses as one built afresh, a damaged cache is
    rebuilt, and a cache folder that cannot be made means no cache."""
    from qsrsim.allow import pddl_grammar as pddl
    text = (ROOT / "scenes" / "release.pddl").read_text()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    cache = tmp_path / "cache" / "qsrsim" / "pddl-grammar.lark"
    assert pddl.grammar_cache() == str(cache)
    expected = DomainParser()(text)
    try:
        pddl._grammar.cache_clear()
        assert pddl.parse_domain_text(text) == expected       # built, then saved
        assert cache.stat().st_size > 1000
        pddl._grammar.cache_clear()
        assert pddl.parse_domain_text(text) == expected       # read from the cache
        cache.write_bytes(cache.read_bytes()[:500])          # cut short
        pddl._grammar.cache_clear()
        with pytest.warns(CacheWarning, match="damaged or not readable"):   # one line
            assert pddl.parse_domain_text(text) == expected
        (tmp_path / "file").write_text("")
        monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "file"))
        assert pddl.grammar_cache() is None
        pddl._grammar.cache_clear()
        assert pddl.parse_domain_text(text) == expected
    finally:
        pddl._grammar.cache_clear()


# ------------------------------------------- the one writer keeps the rest

def _without(after: str, inserted: str) -> str:
    """``after`` without the one insertion of ``inserted`` (after a newline and
    an indentation, or after a space, as the writer lays items out) in its
    ``define`` (the comments above it may name the atom)."""
    rx = re.compile(r"(\n[ \t]*| )" + re.escape(inserted))
    found = list(rx.finditer(after, after.index("(define")))
    assert len(found) == 1, (inserted, after)
    return after[:found[0].start()] + after[found[0].end():]


_comment = st.text(alphabet="abc ()?-;", max_size=12).map(lambda s: " ; " + s)
_indent = st.sampled_from(["", " ", "  ", "\t", "      "])


@settings(max_examples=60, deadline=None)
@given(comments=st.lists(st.one_of(st.just(""), _comment), min_size=60, max_size=60),
       indents=st.lists(_indent, min_size=60, max_size=60))
def test_edit_keeps_any_layout_and_comments_byte_for_byte(comments, indents):
    """A release domain with other indentation and comments (holding
    parentheses) at line ends: the edit only inserts, and what it inserts is
    the declaration and the literal, each after whitespace."""
    lines = DOMAIN.read_text().splitlines()
    text = "\n".join(
        (ind + line.lstrip() if line.strip() else line)
        + (com if line.strip() and not line.lstrip().startswith(";") else "")
        for line, com, ind in zip(lines, comments, indents)) + "\n"
    edit = edit_domain(text, "release")
    assert _without(_without(edit.text, edit.declaration), edit.literal) == text
    assert edit_domain(edit.text, "release").text == edit.text


@settings(max_examples=40, deadline=None)
@given(comment=_comment, facts=st.lists(st.sampled_from(
    [("allowed", "die", "table"), ("free", "die"), ("above", "die", "table")]), max_size=4))
def test_init_facts_only_insert(comment, facts):
    text = PROBLEM.read_text().replace("(free die))", f"(free die){comment}\n  )")
    out = add_init_facts(text, facts)
    for fact in dict.fromkeys(facts):
        if fact != ("free", "die"):                 # already in :init
            out = _without(out, "(" + " ".join(fact) + ")")
    assert out == text


def test_operator_on_release_pddl_is_the_golden_file(tmp_path):
    """``qsrsim operator scenes/release.pddl`` writes tests/data/pddl's golden copy."""
    out = tmp_path / "out.pddl"
    add_allowed_file(DOMAIN, "release", out)
    assert out.read_bytes() == (DATA / "release_allowed.pddl").read_bytes()


# ------------------------------------------------------ qsrsim plan's PDDL

def test_plan_problem_is_written_as_before(tmp_path):
    """The problem of two_in_bin's second round (the brick refused in the
    world the ball left), byte for byte as qsrsim plan wrote it before."""
    from types import SimpleNamespace

    from qsrsim.pipeline.plan import write_problem
    objects = [SimpleNamespace(body=SimpleNamespace(name=n), target="bin")
               for n in ("ball", "brick")]
    task = SimpleNamespace(objects=objects, name="two_in_bin",
                           path=Path("scenes/tasks/two_in_bin.toml"),
                           obj=lambda n: next(o for o in objects if o.body.name == n))
    worlds = {(): "f67294ba7882", ("ball",): "4496fabffd1a"}
    knowledge = {("f67294ba7882", "ball"): SimpleNamespace(usable=True),
                 ("4496fabffd1a", "brick"): SimpleNamespace(usable=False)}
    named = write_problem(task, worlds, knowledge, tmp_path / "problem.pddl")
    assert (tmp_path / "problem.pddl").read_bytes() == \
        (DATA / "plan_two_in_bin_problem.pddl").read_bytes()
    assert named["w_4496fabffd1a"] == ("ball",) and named["u3"] == ("brick", "ball")


def _signatures(domain) -> dict:
    """{predicate: [type tags of each argument]} of a parsed domain."""
    return {p.name: [sorted(t.type_tags) for t in p.terms] for p in domain.predicates}


def test_plan_domain_agrees_with_release_pddl():
    """The plan's domain (package data) is scenes/release.pddl with worlds:
    the same types of object, the same declarations of the predicates both
    have, and a release that needs and does what release.pddl's does."""
    from qsrsim.pipeline.plan.pddl_problem import DOMAIN_FILE, domain_text
    assert domain_text() == DOMAIN_FILE.read_text()
    plan_dom, release = DomainParser()(domain_text()), DomainParser()(DOMAIN.read_text())
    assert {"movable", "surface"} <= {str(t) for t in plan_dom.types}
    ours, theirs = _signatures(plan_dom), _signatures(release)
    common = set(ours) & set(theirs)
    assert common >= {"hand-empty", "holding", "above", "on"}
    assert {p: ours[p] for p in common} == {p: theirs[p] for p in common}
    a, b = (next(x for x in d.actions if x.name == "release") for d in (plan_dom, release))

    def words(formula):
        return {str(c) for c in (formula.operands if isinstance(formula, And) else [formula])}
    assert words(b.precondition) <= words(a.precondition)
    assert words(b.effect) <= words(a.effect)
    assert [str(v) for v in a.parameters][:2] == [str(v) for v in b.parameters]


def test_one_writer_of_new_pddl_files():
    """Only allow/pddl_writer.py lays out a PDDL file of its own; the rest of
    the package edits texts through it."""
    src = ROOT / "src" / "qsrsim"
    writers = sorted(str(p.relative_to(src)) for p in src.rglob("*.py")
                     if re.search(r"\(define \((domain|problem) ", p.read_text()))
    assert writers == ["allow/pddl_writer.py"]
