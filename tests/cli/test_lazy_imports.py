"""Start-up of `qsrsim label` (issue 16): only what the verb and the scene need
is imported.  Checked in a fresh interpreter through sys.modules (not timed)."""
import json
import subprocess
import sys

from helpers import ROOT

NEVER_FOR_BOXES = ("trimesh", "scipy", "sklearn", "rerun", "pandas", "dask", "matplotlib",
                   "networkx", "tqdm", "pyarrow.compute")
#: nor, labelling in process (--jobs 1), these (each some 10-20 ms to import):
#: the pool, clingo's AST (only a scene's own logic files or consts need
#: it) and numpy.ma (which pyarrow imports to convert an ndarray)
NEVER_IN_PROCESS = ("multiprocessing", "clingo.ast", "numpy.ma")


def _imported(code: str, modules=NEVER_FOR_BOXES) -> list[str]:
    probe = (code + "\nimport sys, json\n"
             f"print(json.dumps(sorted(m for m in {modules!r} if m in sys.modules)))")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       cwd=ROOT, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_parsing_label_arguments_imports_no_heavy_package():
    code = ("from qsrsim.cli import build_parser\n"
            "args = build_parser().parse_args(['label', 'scenes/die_table.toml', '-n', '2', "
            "'-o', 'x.parquet'])\n"
            "assert args.verb == 'label' and args.n == 2")
    assert _imported(code) == []


def test_labelling_a_scene_of_boxes_imports_no_mesh_or_learning_package(tmp_path):
    out = tmp_path / "d.parquet"
    code = ("from qsrsim.cli import main\n"
            f"assert main(['label', 'scenes/die_table.toml', '-n', '2', '--jobs', '1', "
            f"'--no-progress', '-o', {str(out)!r}]) == 0")
    assert _imported(code, NEVER_FOR_BOXES + NEVER_IN_PROCESS) == []
    assert out.exists()
