"""The shell sessions of README.md and docs/*.md, run as written.

Every fenced block of README.md or of a page of docs/ whose lines start
with ``$ `` is a session: each ``$ COMMAND`` runs in bash, in a folder where ``scenes/``
and ``logic/`` are the repository's, and the lines shown under it must
appear in its output in that order (``...`` stands for any text).
``$ cat FILE`` shows a file the reader writes: the test writes it.
``qsrsim evaluate`` runs with small sizes (the README's figures come from
the long default run; here only the command and its output form are
checked). The README's sessions run first, then each page's, in one
folder, so a page may use what the README's sessions wrote
(``runs/die_table/``). The other tests check that docs/asp.md is what
tools/asp_doc.py writes, and that every relative link of these pages
reaches a file and, with ``#anchor``, one of its headings.
"""

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT

README = ROOT / "README.md"
DOCS = ROOT / "docs"


def pages() -> list[Path]:
    """README.md, CHANGELOG.md, then every page of docs/ (sorted)."""
    return [README, ROOT / "CHANGELOG.md", *sorted(DOCS.glob("*.md"))]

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
    assert found and any(c.startswith("qsrsim run ") for c in commands)
    assert any("python -m clingo logic/allowed.lp" in c for c in commands)
    everywhere = [s for page in pages() for s in sessions(page.read_text())]
    commands = [c for s in everywhere for c, _ in s]
    assert len(everywhere) >= 2
    assert any(c.startswith("qsrsim evaluate ") for c in commands)
    for verb in ("describe", "label", "fit", "allowed", "certify", "plan"):
        assert any(c.startswith(f"qsrsim {verb} ") for c in commands), verb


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
    for steps in [s for page in pages() for s in sessions(page.read_text())]:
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


def test_asp_reference_is_current():
    """docs/asp.md is what ``python tools/asp_doc.py`` writes from logic/."""
    spec = importlib.util.spec_from_file_location("asp_doc", ROOT / "tools" / "asp_doc.py")
    asp_doc = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("asp_doc", asp_doc)      # its dataclass looks itself up there
    spec.loader.exec_module(asp_doc)
    assert (DOCS / "asp.md").read_text() == asp_doc.page(), \
        "docs/asp.md is out of date: run python tools/asp_doc.py"


def anchors(text: str) -> set[str]:
    """The anchors GitHub gives the headings of a Markdown text."""
    out = set()
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    for title in re.findall(r"^#+ (.+)$", text, flags=re.M):
        slug = re.sub(r"[^\w\- ]", "", title.strip().lower()).replace(" ", "-")
        base, n = slug, 1
        while slug in out:
            slug, n = f"{base}-{n}", n + 1
        out.add(slug)
    return out


def test_links_reach_a_file_and_a_heading():
    """Every relative link of README.md and docs/ names a file of the
    repository and, with #anchor, one of that file's headings."""
    for page in pages():
        text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target):
                continue
            file, _, anchor = target.partition("#")
            dest = (page.parent / file).resolve() if file else page
            assert dest.exists(), f"{page.name}: link to {target}: no such file"
            if anchor and dest.suffix == ".md":
                assert anchor in anchors(dest.read_text()), \
                    f"{page.name}: link to {target}: no such heading"


def test_readme_is_a_front_page():
    """At most 250 lines, and no page names an issue or a pass."""
    assert len(README.read_text().splitlines()) <= 250
    for page in pages():
        text = page.read_text()
        assert not re.search(r"\bissues? \d+|#\d{2,}\b", text), page.name
        assert not re.search(r"\b(first|second|third|fourth|fifth|sixth|seventh|eighth|"
                             r"ninth) pass\b", text, flags=re.I), page.name
