"""Chain files (TOML, JSON) describe the same chains as the Python calls."""

import json
from pathlib import Path

import numpy as np
import pytest

import serialdyn as sd
from serialdyn.descriptions.files import tomllib

EXAMPLES = Path(__file__).parent.parent / "examples"


def same_dynamics(a, b, params=None):
    rng = np.random.default_rng(5)
    q, v, acc = (rng.uniform(-1, 1, a.n) for _ in range(3))
    np.testing.assert_allclose(a.inverse_dynamics(q, v, acc, params), b.inverse_dynamics(q, v, acc, params), rtol=1e-14)


def test_planar_file_is_sd_planar(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text('type = "planar"\nn = 3\n')
    chain = sd.load(path)
    assert chain.name == "arm" and chain.param_names == sd.planar(3).param_names
    params = np.linspace(0.5, 2, 10)
    same_dynamics(sd.derive(chain), sd.derive(sd.planar(3)), params)


@pytest.mark.parametrize("suffix, text", [(".toml", 'type = "planar"\nn = 3\n'),
                                          (".json", '{"type": "planar", "n": 3}')])
def test_a_byte_order_mark_is_read_past(tmp_path, suffix, text):
    """Windows editors begin UTF-8 files with U+FEFF; the file reads as without it."""
    path = tmp_path / f"arm{suffix}"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert sd.load(path).param_names == sd.planar(3).param_names


def test_dh_json_file_with_expressions_and_friction(tmp_path):
    data = {"type": "dh", "name": "arm", "gravity": [0, 0, -9.81], "links": [
        {"a": 0.5, "alpha": "-pi/2", "d": 0.1, "theta": 0, "mass": 2.0, "com": [0.1, 0, 0],
         "inertia": [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.2]], "viscous": 0.3, "coulomb": 0.1},
        {"a": "L", "alpha": 0, "d": 0, "theta": "pi/4", "joint": "prismatic", "mass": "m2"},
    ]}
    path = tmp_path / "arm.json"
    path.write_text(json.dumps(data))
    chain = sd.load(path)
    assert chain.param_names == ("L", "m2") and chain.kinds == ("revolute", "prismatic")
    assert chain.source == str(path)
    rows = [{k: v for k, v in link.items() if k not in ("mass", "com", "inertia")} for link in data["links"]]
    bodies = [sd.Body(link["mass"], link.get("com", [0, 0, 0]), link.get("inertia", [0] * 6))
              for link in data["links"]]
    same_dynamics(sd.derive(chain), sd.derive(sd.dh(rows, bodies=bodies)), [0.7, 1.5])
    eom = sd.derive(chain)
    friction = eom.evaluate("friction", dtheta=[2.0, -1.0], params=[0.7, 1.5])
    np.testing.assert_allclose(friction, [0.3 * 2.0 + 0.1, 0.0])


@pytest.mark.filterwarnings("ignore::serialdyn.PhysicalConsistencyWarning")
@pytest.mark.parametrize("example", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_every_example_reads_the_same_as_json(tmp_path, example):
    data = tomllib.loads((EXAMPLES / example).read_text())
    path = tmp_path / example.replace(".toml", ".json")
    path.write_text(json.dumps(data))
    toml, other = sd.load(EXAMPLES / example), sd.load(path)
    assert other.param_names == toml.param_names and other.name == toml.name
    params = np.linspace(0.5, 2, len(toml.param_names)) if toml.param_names else None
    same_dynamics(sd.derive(toml), sd.derive(other), params)
