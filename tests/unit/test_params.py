"""One definition of each shared fact (qsrsim.core.params), and its ASP twin."""

import ast
import inspect
from pathlib import Path

import qsrsim
from qsrsim.core import asp, params
from qsrsim.core.paths import logic_file
from qsrsim.describe.vocabulary import load_vocabulary

SRC = Path(qsrsim.__file__).resolve().parent
SHARED = {"PARAMETERS", "UNITS_SI", "UNITS_ASP", "UNIT_SCALE", "AREA_SCALE", "ASPECTS",
          "ASPECT_NAMES", "DEFAULT_LABEL_ASPECTS", "BIN_MUL", "AUG_BIN", "MM", "MM2",
          "_ROW_ASPECTS", "_ASPECT_NAMES", "_SI_UNIT_NAMES"}


def _assigned_names(tree):
    for node in ast.walk(tree):
        targets = node.targets if isinstance(node, ast.Assign) else (
            [node.target] if isinstance(node, ast.AnnAssign) else [])
        for t in targets:
            if isinstance(t, ast.Name):
                yield t.id, node.lineno


def test_shared_facts_are_defined_only_in_core_params():
    offenders = []
    for path in SRC.rglob("*.py"):
        if path == SRC / "core" / "params.py":
            continue
        tree = ast.parse(path.read_text(), filename=str(path))
        offenders += [f"{path.relative_to(SRC)}:{line} {name}"
                      for name, line in _assigned_names(tree) if name in SHARED]
    assert offenders == []


def test_no_literal_copy_of_the_aspects():
    aspects = ast.dump(ast.parse(repr(params.ASPECTS)).body[0].value)
    offenders = []
    for path in SRC.rglob("*.py"):
        if path == SRC / "core" / "params.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Tuple, ast.List)) and ast.dump(
                    ast.Tuple(elts=node.elts, ctx=ast.Load())) == aspects:
                offenders.append(f"{path.relative_to(SRC)}:{node.lineno}")
    assert offenders == []


def test_the_check_sees_a_copy(tmp_path):
    probe = ast.parse('ASPECTS = ("p1", "p2", "p3", "p4", "p5")\n')
    assert [n for n, _ in _assigned_names(probe)] == ["ASPECTS"]


def test_params_lp_is_the_same_table():
    shown = asp.solve([logic_file("params.lp")], extra_text="#show param/4.")
    rows = sorted((s.arguments[1].number, str(s.arguments[0]), str(s.arguments[2]))
                  for s in asp.atoms(shown, "param", 4))
    assert rows == [(k + 1, p, u) for k, (p, u)
                    in enumerate(zip(params.PARAMETERS, params.UNITS_ASP))]
    assert len(params.UNITS_SI) == len(params.PARAMETERS)


def test_aspects_are_those_the_vocabulary_describes():
    assert {p.aspect for p in load_vocabulary()} == set(params.ASPECTS)
    assert tuple(params.ASPECT_NAMES) == params.ASPECTS


def test_default_label_aspects_are_those_of_labels_lp():
    shown = asp.solve([logic_file("labels.lp")], extra_text="#show default_label_aspect/1.")
    got = tuple(sorted(str(s.arguments[0]) for s in asp.atoms(shown, "default_label_aspect", 1)))
    assert got == params.DEFAULT_LABEL_ASPECTS


def test_paper_defaults_reach_the_classifier_and_the_cli():
    from qsrsim.commands import fit
    from qsrsim.learn.nbins import NBinsClassifier
    clf = NBinsClassifier()
    assert (clf.bin_mul, clf.aug_bin) == (params.BIN_MUL, params.AUG_BIN) == (1.8, 4)
    import argparse
    p = argparse.ArgumentParser()
    fit.add_arguments(p)
    defaults = p.parse_args(["data.parquet", "-o", "r.lp"])
    assert (defaults.bin_mul, defaults.aug_bin) == (params.BIN_MUL, params.AUG_BIN)
    from qsrsim.learn.result_format import nbins_model
    src = inspect.signature(nbins_model).parameters
    assert (src["bin_mul"].default, src["aug_bin"].default) == (1.8, 4)
