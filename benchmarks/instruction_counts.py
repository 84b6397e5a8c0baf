"""CasADi instruction counts of the generated C, per function, robot and formulation.

    python benchmarks/instruction_counts.py     # rewrites benchmarks/instruction_counts.json

The JSON is committed so that a change that makes the code bigger (or smaller) shows up in
review; tests/test_instruction_counts.py recomputes it and fails on any difference. For each
function of ``codegen.FUNCTIONS``:

- ``n_instructions``: ``casadi.Function.n_instructions()`` of the SX Function that generate_c
  turns into that C function (inputs, outputs and constants included); null for the forward
  dynamics, which the C composes from the mass matrix, the inverse dynamics and a Cholesky
  solve rather than one SX Function;
- ``c_operations``: the operations per call that generate_c writes into the provenance comment
  of NAME.c (computing instructions, joint sines and cosines included).

Robots: the five arms timed against Pinocchio (benchmarks/c_vs_pinocchio.py: the Panda with
its fingers locked, UR5, Kinova JACO2, xArm7, Z1 with its gripper joint; no joint friction,
as there), the seed's symbolic planar 3R arm and the PUMA 560 of
examples/puma560_standard.toml (with its armature and viscous friction).
"""

import argparse
import importlib.metadata
import json
import re
import sys
import tempfile
from pathlib import Path

import casadi as ca

import serialdyn as sd
from serialdyn.c import codegen
from serialdyn.mechanics.terms import TERMS

ROOT = Path(__file__).resolve().parent.parent
OUTPUT = ROOT / "benchmarks" / "instruction_counts.json"
ROBOTS_DIR = Path(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots"))
ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "wrist_3_link"),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_link_6"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link7"),
    "z1": ("z1_description/urdf/z1.urdf", "gripperMover"),
}
ROBOTS = tuple(ARMS) + ("planar3", "puma560")


def chain(robot):
    if robot in ARMS:
        path, tip = ARMS[robot]
        return sd.from_urdf(ROBOTS_DIR / path, tip=tip, friction=False)
    if robot == "planar3":
        return sd.planar(3)
    return sd.load(ROOT / "examples" / "puma560_standard.toml")


def c_operations(source, name):
    """{function: operations} from the provenance comment of a generated NAME.c."""
    listing = source.split("operations per call", 1)[1].split("*/", 1)[0]
    return {function: int(count) for function, count in re.findall(rf"\*\s+{name}_(\w+)\s+(\d+)\s*$", listing, re.M)}


def n_instructions(eom, formulation):
    """{function: n_instructions()} of the SX Function behind each C function (see above)."""
    unit = codegen.Unit(eom, "count", formulation, loops=False)
    out = {}
    for suffix, (term, _, _) in codegen.FUNCTIONS.items():
        if suffix == "forward_dynamics":
            out[suffix] = None
            continue
        inputs = TERMS[term] + ("params",)
        function = ca.Function(suffix, [unit.symbols[x] for x in inputs], [ca.densify(unit.expression(term))])
        out[suffix] = function.n_instructions()
    return out


def counts(robots=ROBOTS):
    """{robot: {"n": DOF, formulation: {function: {"n_instructions", "c_operations"}}}}."""
    out = {}
    for robot in robots:
        eom = sd.derive(chain(robot))
        out[robot] = {"n": eom.n}
        for formulation in codegen.FORMULATIONS:
            with tempfile.TemporaryDirectory() as tmp:
                _, source = sd.generate_c(eom, tmp, robot, formulation=formulation)
                operations = c_operations(Path(source).read_text(), robot)
            instructions = n_instructions(eom, formulation)
            out[robot][formulation] = {f: {"n_instructions": instructions[f], "c_operations": operations[f]}
                                       for f in codegen.FUNCTIONS}
    return out


def dumps(document):
    """JSON with one function per line, so that a review diff shows which functions changed."""
    lines = [f'{{"casadi": {json.dumps(document["casadi"])}, "serialdyn": {json.dumps(document["serialdyn"])},',
             ' "robots": {']
    for r, (robot, entry) in enumerate(document["robots"].items()):
        lines.append(f'  {json.dumps(robot)}: {{"n": {entry["n"]},')
        formulations = [f for f in entry if f != "n"]
        for k, formulation in enumerate(formulations):
            lines.append(f'   {json.dumps(formulation)}: {{')
            functions = entry[formulation]
            lines += [f'    {json.dumps(name)}: {json.dumps(value)}' + ("," if j + 1 < len(functions) else "")
                      for j, (name, value) in enumerate(functions.items())]
            lines.append("   }" + ("," if k + 1 < len(formulations) else ""))
        lines.append("  }" + ("," if r + 1 < len(document["robots"]) else ""))
    return "\n".join(lines + [" }", "}"]) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--output", type=Path, default=OUTPUT)
    args = ap.parse_args(argv)
    document = {"casadi": ca.__version__, "serialdyn": sd.__version__, "robots": counts()}
    args.output.write_text(dumps(document))
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
