"""The package as a whole: the core never imports viser; the CLI; the README's example; lint."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = [
    "webviz",
    "webviz.arm",
    "webviz.kinematics",
    "webviz.errors",
    "webviz.chain",
    "webviz.numeric_ik",
    "webviz.arm5",
    "webviz.follow",
    "webviz.robot",
    "webviz.robots",
    "webviz.meshes",
    "webviz.check",
    "webviz.bench",  # (not core, but only its app section imports the UI, when it runs)
    "webviz.planning",
    "webviz.laws",
    "webviz.metrics",
    "webviz.files",
    "webviz.jets",
    "webviz.ppoly",
    "webviz.trajectory",
    "webviz.limits",
    "webviz.display",
]


def run(*args, **kwargs):
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=ROOT, **kwargs
    )


def test_core_imports_without_viser():
    code = (
        "import sys; sys.modules['viser'] = None\n"  # any 'import viser' now fails
        f"import {', '.join(CORE)}\n"
        "import webviz; arm = webviz.load_arm(); webviz.fk(arm, [0] * 5)\n"
        "assert 'viser' not in [m.split('.')[0] for m in sys.modules if sys.modules[m]]"
    )
    out = run("-c", code)
    assert out.returncode == 0, out.stderr


def test_help_lists_the_subcommands():
    out = run("-m", "webviz", "--help")
    assert out.returncode == 0
    assert "bench" in out.stdout and "plan" in out.stdout


def test_unknown_bench_section_is_one_line_and_nonzero():
    out = run("-m", "webviz", "bench", "--only", "nonsense")
    assert out.returncode != 0
    assert out.stderr.strip().count("\n") == 0 and "unknown bench section" in out.stderr
    assert "Traceback" not in out.stderr


def test_readme_python_examples_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples write files
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})


def test_ruff_is_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed (it is in the test extra)")
    out = subprocess.run(
        [ruff, "check", "webviz", "tests"], capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 0, out.stdout + out.stderr
    out = subprocess.run(
        [ruff, "format", "--check", "webviz", "tests"], capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 0, "run: ruff format webviz tests\n" + out.stdout + out.stderr


def test_bench_quick_runs_every_section_and_writes_a_chart(tmp_path):
    import json

    svg = tmp_path / "bench.svg"
    out = run("-m", "webviz", "bench", "--quick", "--json", "--svg", str(svg), timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout)
    import webviz
    from webviz.bench import SECTIONS

    assert set(result["sections"]) == set(SECTIONS)
    assert result["machine"]["python"] and result["quick"] is True
    methods = {k.split()[0] for k in result["sections"]["methods"]["cases"]}
    verdict = result["sections"]["verdict"]["verdict"]
    assert {(r["method"], r["space"]) for r in verdict} == {
        (m, s) for m in webviz.METHODS for s in ("joint", "task")
    }
    assert all(r["plan"] > 0 and r["sampled"] > 0 for r in verdict)

    assert methods == set(webviz.METHODS)
    rows = result["sections"]["quality"]["quality"]
    assert {r["method"] for r in rows} == set(webviz.METHODS)
    assert svg.read_text().startswith("<svg") and "quintic" in svg.read_text()
