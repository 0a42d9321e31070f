"""The README's shell sessions, run as written (issue 15).

Every fenced block of README.md whose lines start with ``$ `` is a
session: each ``$ COMMAND`` runs in bash, in a folder where ``scenes/``
and ``logic/`` are the repository's, and the lines shown under it must
appear in its output in that order (``...`` stands for any text).
``$ cat FILE`` shows a file the reader writes: the test writes it.
``qsrsim evaluate`` runs with small sizes (the README's figures come from
the long default run; here only the command and its output form are
checked).
"""

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

README = ROOT / "README.md"

#: options added to a README command so that the test stays short
SMALL = {"evaluate": ["--sizes", "60,120", "--seeds", "1", "--test", "40",
                      "--methods", "nbins,tree", "--no-validation"]}


def sessions(text: str) -> list[list[tuple[str, list[str]]]]:
    """The ``$``-sessions of a Markdown text: [[(command, shown lines)]]."""
    out = []
    for block in re.findall(r"^```[a-z]*\n(.*?)^```", text, flags=re.S | re.M):
        lines = block.splitlines()
        if not lines or not lines[0].startswith("$ "):
            continue
        steps = []
        for line in lines:
            if line.startswith("$ "):
                steps.append((line[2:], []))
            elif line.strip():
                steps[-1][1].append(line)
        out.append(steps)
    return out


def pattern(shown: str) -> re.Pattern:
    """A shown line as a regex: ``...`` matches any text; spaces are exact."""
    return re.compile(".*?".join(re.escape(p) for p in shown.split("...")))


def expect_in_order(shown: list[str], output: str, command: str) -> None:
    lines = output.splitlines()
    at = 0
    for want in shown:
        if want.strip() == "...":
            continue
        rx = pattern(want)
        while at < len(lines) and not rx.search(lines[at]):
            at += 1
        assert at < len(lines), f"`{command}` did not print {want!r}:\n{output}"
        at += 1


def test_readme_has_sessions():
    found = sessions(README.read_text())
    commands = [c for s in found for c, _ in s]
    assert len(found) >= 2 and any(c.startswith("qsrsim run ") for c in commands)
    assert any("python -m clingo logic/allowed.lp" in c for c in commands)
    assert any(c.startswith("qsrsim evaluate ") for c in commands)


@pytest.mark.slow
def test_readme_sessions_are_true(tmp_path):
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    (tmp_path / "logic").symlink_to(ROOT / "logic")
    bindir = tmp_path / "bin"
    bindir.mkdir()
    (bindir / "qsrsim").write_text(f'#!/bin/sh\nexec "{sys.executable}" -m qsrsim "$@"\n')
    (bindir / "python").write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    for f in bindir.iterdir():
        f.chmod(0o755)
    env = dict(os.environ, PATH=f"{bindir}{os.pathsep}{os.environ['PATH']}")
    for steps in sessions(README.read_text()):
        for command, shown in steps:
            argv = shlex.split(command)
            if argv[0] == "cat" and len(argv) == 2:
                (tmp_path / argv[1]).write_text("\n".join(shown) + "\n")
            if argv[0] == "qsrsim" and argv[1] in SMALL:
                command += " " + " ".join(SMALL[argv[1]])
            r = subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env,
                               capture_output=True, text=True, timeout=900)
            status = 0          # a shown last line "[exit N]" states another status
            if shown and re.fullmatch(r"\[exit (\d+)\]", shown[-1].strip()):
                status = int(shown[-1].strip()[6:-1])
                shown = shown[:-1]
            assert r.returncode == status, f"`{command}` exited {r.returncode}:\n{r.stderr}"
            expect_in_order(shown, r.stdout, command)


def test_matching_rules():
    out = "a b\nholds(x) holds(y) limit(z,1,2)\nend"
    expect_in_order(["holds(x) ... limit(z,1,2)", "end"], out, "c")
    with pytest.raises(AssertionError):
        expect_in_order(["end", "a b"], out, "c")          # order matters
    with pytest.raises(AssertionError):
        expect_in_order(["limit(z,1,3)"], out, "c")
