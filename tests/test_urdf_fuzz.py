"""Seeded mutation fuzzing of real URDFs: whatever the file, sd.from_urdf raises
SerialdynError or gives a chain whose I, gravity and τ are finite at a random state.

Each mutant applies a few edits to the parsed tree of a real file (an attribute set to
another file's name, a special number, garbage; an attribute or element removed or
duplicated; a mimic or a joint added) or to its bytes (a number replaced, a byte flipped,
the file cut short). The seeds are fixed, so a failure names its mutant and is reproduced
by running the test again.
"""

import copy
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import serialdyn as sd
from pin_oracle import EXAMPLE_ROBOTS

FILES = [Path(__file__).parent / "urdf" / "odd_arm.urdf", EXAMPLE_ROBOTS / "ur_description/urdf/ur5_robot.urdf"]
MUTANTS = 300   # per file: under 20 s in all on a loaded 2-core machine
NUMBERS = ["0", "-0", "1e200", "-1e308", "1e400", "1e100", "1e-320", "nan", "inf", "-inf", "1_000", "",
           "0x1p3", "1" + "0" * 400, "-1", "3.5", "0 0", "1 2 3 4", "1e200 1e200 0", "nan 0 0", "0 0 0",
           "1e-300 1e-300 0", "1.5707963267948966 0 0"]
WORDS = ["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "world", "*/", "é", " ", "a b"]


def mutant(text, rng):
    """One mutated URDF text: tree edits usually, byte edits sometimes."""
    if rng.random() < 0.25:
        return _byte_edit(text.encode(), rng)
    root = ET.fromstring(text)
    for _ in range(rng.integers(1, 4)):
        _tree_edit(root, rng)
    return ET.tostring(root)


def _tree_edit(root, rng):
    elements = list(root.iter())
    names = [e.get("name") for e in elements if e.get("name")] + [e.get("link") for e in elements if e.get("link")]
    element = elements[rng.integers(len(elements))]
    edit = rng.integers(6)
    if edit == 0 and element.attrib:
        key = rng.choice(sorted(element.attrib))
        pool = NUMBERS + WORDS + names
        element.set(key, str(pool[rng.integers(len(pool))]))
    elif edit == 1 and element.attrib:
        del element.attrib[rng.choice(sorted(element.attrib))]
    elif edit in (2, 3):
        parent = next((p for p in elements if element in list(p)), None)
        if parent is not None:
            if edit == 2:
                parent.remove(element)
            else:
                parent.append(copy.deepcopy(element))
    elif edit == 4:
        joints = root.findall("joint")
        if len(joints) > 1:
            joint, copied = (joints[k] for k in rng.choice(len(joints), 2, replace=False))
            ET.SubElement(joint, "mimic", joint=copied.get("name", ""),
                          multiplier=str(rng.choice(["1", "-2", "1e60"])), offset=str(rng.choice(["0", "0.3", "1e99"])))
    elif edit == 5 and len(names) > 1:
        parent, child = (names[k] for k in rng.choice(len(names), 2, replace=False))
        joint = ET.SubElement(root, "joint", name=f"fuzz{rng.integers(1000)}", type=str(rng.choice(WORDS[:4])))
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)


def _byte_edit(data, rng):
    edit = rng.integers(3)
    if edit == 0:
        return data[: rng.integers(len(data))]
    if edit == 1:
        at = rng.integers(len(data))
        return data[:at] + bytes([rng.integers(256)]) + data[at + 1:]
    digits = [k for k, b in enumerate(data) if chr(b).isdigit()]
    at = digits[rng.integers(len(digits))]
    return data[:at] + str(rng.choice(NUMBERS)).encode() + data[at + 1:]


def tips(text):
    """None (the default tip) and the links of the original file."""
    return [None] + [link.get("name") for link in ET.fromstring(text).findall("link")]


def finite_at_random_state(chain, rng):
    eom = sd.derive(chain)
    theta, dtheta, ddtheta = (rng.uniform(-3, 3, chain.n) for _ in range(3))
    for name, value in (("I", eom.mass_matrix(theta)), ("gravity", eom.evaluate("gravity", theta=theta)),
                        ("tau", eom.inverse_dynamics(theta, dtheta, ddtheta))):
        assert np.all(np.isfinite(value)), f"{name} = {value} at theta = {theta}"


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_mutated_urdfs_give_serialdyn_errors_or_finite_dynamics(tmp_path, path):
    text = path.read_text()
    rng = np.random.default_rng(18)
    candidates, accepted = tips(text), 0
    for k in range(MUTANTS):
        data = mutant(text, rng)
        tip = candidates[rng.integers(len(candidates))]
        target = tmp_path / f"mutant{k}.urdf"
        target.write_bytes(data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sd.PhysicalConsistencyWarning)
            warnings.simplefilter("error", RuntimeWarning)
            try:
                chain = sd.from_urdf(target, tip=tip)
            except sd.SerialdynError:
                continue
            except Exception as error:
                pytest.fail(f"mutant {k} of {path.name} (tip {tip!r}, kept in {target}): "
                            f"{type(error).__name__}: {error}")
            finite_at_random_state(chain, rng)
            accepted += 1
    assert 0 < accepted < MUTANTS   # the mutants reach both sides
