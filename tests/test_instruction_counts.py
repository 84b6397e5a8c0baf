"""The committed instruction counts (benchmarks/instruction_counts.json) are today's.

Derives every robot of benchmarks/instruction_counts.py and generates its C (nothing is
compiled), so that a change that makes the generated code bigger or smaller is seen and
reviewed, not found later in a benchmark.
"""

import importlib.util
import json
from pathlib import Path

import casadi as ca

SCRIPT = Path(__file__).parent.parent / "benchmarks" / "instruction_counts.py"


def load_script():
    spec = importlib.util.spec_from_file_location("instruction_counts", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def differences(committed, now, where=()):
    """Every leaf where two nested dicts differ, as 'a/b/c: old -> new'."""
    if not (isinstance(committed, dict) and isinstance(now, dict)):
        return [] if committed == now else [f"{'/'.join(where)}: {committed} -> {now}"]
    out = []
    for key in sorted(set(committed) | set(now)):
        out += differences(committed.get(key, "missing"), now.get(key, "missing"), where + (key,))
    return out


def test_differences_finds_a_changed_leaf_and_a_missing_one():
    old = {"panda": {"recursive": {"gravity": {"c_operations": 108}}}}
    new = {"panda": {"recursive": {"gravity": {"c_operations": 109}, "tau": {}}}}
    assert differences(old, new) == ["panda/recursive/gravity/c_operations: 108 -> 109",
                                     "panda/recursive/tau: missing -> {}"]
    assert differences(old, old) == []


def test_committed_counts_are_current():
    script = load_script()
    committed = json.loads(script.OUTPUT.read_text())
    changed = differences(committed["robots"], script.counts())
    assert not changed, (
        f"the generated code's size changed ({len(changed)} counts; committed with casadi "
        f"{committed['casadi']}, now {ca.__version__}):\n  " + "\n  ".join(changed[:40])
        + "\nIf the change is intended, rerun `python benchmarks/instruction_counts.py`, review "
        "the diff of benchmarks/instruction_counts.json and commit it with the change.")
