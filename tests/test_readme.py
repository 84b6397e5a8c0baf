"""Every ```python block of README.md runs as written, each on its own (as a reader pastes it)."""

import re
from pathlib import Path

README = Path(__file__).parent.parent / "README.md"


def python_blocks(text):
    return re.findall(r"^```python\n(.*?)^```$", text, re.S | re.M)


def test_every_python_block_runs_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)         # the Panda block writes out/panda.h, out/panda.c
    monkeypatch.setenv("SERIALDYN_CACHE", str(tmp_path / "cache"))
    blocks = python_blocks(README.read_text())
    assert len(blocks) == 3, "README.md: expected the planar, the Panda and the task-space blocks"
    for k, block in enumerate(blocks):
        exec(compile(block, f"README.md, python block {k + 1}", "exec"), {"__name__": "__readme__"})
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["panda.c", "panda.h"]


def test_the_quickstart_and_the_test_command_are_what_ci_runs():
    shell = re.findall(r"^```\n(.*?)\n```$", README.read_text(), re.M)
    assert shell[:2] == ["pip install . && serialdyn show examples/planar3r.toml && serialdyn derive "
                         "examples/planar3r.toml --out build", 'pip install -e ".[test]" && python -m pytest -q']
