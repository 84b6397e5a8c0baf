"""How long sd.from_urdf takes against the number of links: it should grow linearly.

    python benchmarks/urdf_parse.py [--links 1000 2000 4000 8000 16000 32000]

Each file is one revolute joint followed by n fixed links, each with an <inertial>, all
lumped into the one body: in a row (``row``, each link fixed to the one before) or all fixed
to the moving link (``star``). Printed: the links, the file size, the median wall time of
three reads, and the time per link, which stays flat when the parser is linear (the
quadratic parser before issue 18 took 3.8 s for 4,000 links and 68.6 s for 16,000).
"""

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import serialdyn as sd

INERTIAL = ('<inertial><origin xyz="0.01 0 0.02"/><mass value="0.1"/>'
            '<inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial>')
SHAPES = ("row", "star")


def urdf(n, shape="row"):
    """A URDF text: base -revolute-> l0, then n fixed links l1..ln in a ``row`` or a ``star``."""
    parts = ['<robot name="long"><link name="base"/>', f'<link name="l0">{INERTIAL}</link>',
             '<joint name="j0" type="revolute"><parent link="base"/><child link="l0"/>'
             '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>']
    for k in range(1, n + 1):
        parent = f"l{k - 1}" if shape == "row" else "l0"
        parts.append(f'<link name="l{k}">{INERTIAL}</link><joint name="f{k}" type="fixed">'
                     f'<parent link="{parent}"/><child link="l{k}"/><origin xyz="0.001 0 0" rpy="0 0 0.01"/></joint>')
    return "".join(parts) + "</robot>"


def seconds(path, repeat=3):
    """The median wall time of ``repeat`` reads of the file."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        sd.from_urdf(path)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--links", type=int, nargs="+", default=[1000, 2000, 4000, 8000, 16000, 32000])
    args = parser.parse_args()
    print(f"{'shape':6} {'links':>7} {'MB':>6} {'seconds':>8} {'us/link':>8}")
    with tempfile.TemporaryDirectory() as folder:
        for shape in SHAPES:
            for n in args.links:
                path = Path(folder) / f"{shape}{n}.urdf"
                path.write_text(urdf(n, shape))
                t = seconds(path)
                print(f"{shape:6} {n:7d} {path.stat().st_size / 1e6:6.2f} {t:8.3f} {1e6 * t / n:8.1f}", flush=True)


if __name__ == "__main__":
    main()
