"""URDF parsing takes time linear in the number of links (issue 18: 16,000 fixed links
took 68.6 s when each link scanned every joint)."""

import importlib.util
import time
from pathlib import Path

import serialdyn as sd

SCRIPT = Path(__file__).parent.parent / "benchmarks" / "urdf_parse.py"


def load_script():
    spec = importlib.util.spec_from_file_location("urdf_parse", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def cpu_seconds(path):
    """This process's CPU time for one read: other processes on a loaded machine barely move it."""
    start = time.process_time()
    chain = sd.from_urdf(path)
    return time.process_time() - start, chain


def test_twenty_thousand_links_take_about_ten_times_two_thousand(tmp_path):
    """Linear: the ratio is 10; quadratic, 100. Refused above 30, room for a noisy machine."""
    urdf = load_script().urdf
    times = {}
    for n in (2000, 20000):
        path = tmp_path / f"row{n}.urdf"
        path.write_text(urdf(n))
        runs = [cpu_seconds(path) for _ in range(2 if n == 2000 else 1)]
        times[n] = min(t for t, _ in runs)
        chain = runs[0][1]
        assert chain.n == 1 and float(chain.bodies[0].mass) == lumped_mass(n)
    assert times[20000] < 30 * times[2000], times


def lumped_mass(n):
    """Every link l0..ln weighs 0.1 and all are lumped into the one body."""
    return sum(0.1 for _ in range(n + 1))
