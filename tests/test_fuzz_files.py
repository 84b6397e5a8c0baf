"""Seeded fuzzing of the chain files: only SerialdynError, and finite dynamics when accepted.

The seeds are the example chain files (TOML, and the same data as JSON). Each round mutates
one seed, either its text (bytes cut, repeated, replaced, or hostile tokens inserted) or one
of its values (replaced by a hostile value, deleted, or an unknown key added), then loads
it. A refusal must be a SerialdynError; an accepted chain must give finite I, gravity and τ
at a random state (with random values for its symbols, if any). Fixed seeds and counts: a
failure names its round, and the round replays alone (``ROUND=...``).
"""

import copy
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import serialdyn as sd
from serialdyn.descriptions.files import tomllib

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.toml"))
TEXT_ROUNDS = 500
VALUE_ROUNDS = 400
# Per input: far above what any of them takes, far below a hang.
SECONDS_PER_INPUT = 5.0

TOKENS = [b"[" * 2000, b"{" * 2000, b'"', b"'", b"]]", b"[[links]]\n", b"=", b"\n", b"\x00", b"\xff\xfe",
          b"1e400", b"-1e400", b"nan", b"inf", b"1" + b"0" * 400, b"7" * 5000, b'"\xe1\xb5\x83"',
          b'"' + b"-" * 100000 + b'1"', b'"' + b"a+" * 100000 + b'a"', b'"pi/0"', b'"0/0"', b"-", b"0x10",
          b"1_000", b"true", b"1979-05-27", b'"' + b"(" * 150 + b"1" + b")" * 150 + b'"']
VALUES = [0, 0.0, -1, -1e-300, 1e-320, 1e50, -1e50, 1e51, 1e200, 10**400, 2**63, True, None, "", " ",
          "a", "m1", "theta1", "pi", "pi/2", "-pi/2", "a+b", "x**3", "2**2000", "1e49*1e49", "1/0", "0/0",
          "ᵃ", "α", "sqrt(2)", "__import__('os')", "-" * 201, "a" * 300, [], [1], [1, 2, 3], [[1, 2, 3]] * 3,
          [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0]], {"a": 1}, "revolute", "prismatic", "standard",
          "modified", "planar", "dh", [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]],
          [0, 0, 0, 0, 0, 0], [1, 1, 3, 0, 0, 0], [1, 1, 1, 2, 0, 0]]


def seeds():
    """(name, TOML bytes, parsed data) of every example."""
    return [(path.name, path.read_bytes(), tomllib.loads(path.read_text())) for path in EXAMPLES]


def mutate_text(raw, rng):
    data = bytearray(raw)
    start = int(rng.integers(0, len(data)))
    stop = min(len(data), start + int(rng.integers(1, 40)))
    choice = rng.integers(4)
    if choice == 0:
        del data[start:stop]
    elif choice == 1:
        data[start:start] = data[start:stop] * int(rng.integers(2, 50))
    elif choice == 2:
        data[start] = int(rng.integers(0, 256))
    else:
        data[start:start] = TOKENS[int(rng.integers(len(TOKENS)))]
    return bytes(data)


def leaves(data, path=()):
    """Every (path, value) of nested dicts and lists."""
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    out = [(path, data)] if path else []
    for key, value in items:
        out += leaves(value, path + (key,))
    return out


def mutate_value(data, rng):
    data = copy.deepcopy(data)
    places = leaves(data)
    path, _ = places[int(rng.integers(len(places)))]
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    choice = rng.integers(6)
    if choice == 0 and isinstance(parent, dict):
        del parent[path[-1]]
    elif choice == 1 and isinstance(parent, dict):
        parent["unknown"] = 1
    elif choice == 2:
        parent[path[-1]] = float(rng.normal() * 10.0 ** rng.integers(-5, 60))
    else:
        parent[path[-1]] = copy.deepcopy(VALUES[int(rng.integers(len(VALUES)))])
    return data


def as_json(data):
    """JSON text; Python's json writes integers of any size, as a hostile file would."""
    return json.dumps(data).encode()


def inputs():
    """(round, label, suffix, bytes): the text mutations, then the value mutations as JSON."""
    rng = np.random.default_rng(2026)
    examples = seeds()
    for k in range(TEXT_ROUNDS):
        name, raw, data = examples[k % len(examples)]
        if k % 2:
            yield k, f"text of {name} as JSON", ".json", mutate_text(as_json(data), rng)
        else:
            yield k, f"text of {name}", ".toml", mutate_text(raw, rng)
    for k in range(VALUE_ROUNDS):
        name, _, data = examples[k % len(examples)]
        yield TEXT_ROUNDS + k, f"a value of {name}", ".json", as_json(mutate_value(data, rng))


def check_finite(chain, rng):
    eom = sd.derive(chain)
    theta, dtheta, ddtheta = rng.uniform(-np.pi, np.pi, eom.n), rng.uniform(-2, 2, eom.n), rng.uniform(-3, 3, eom.n)
    params = rng.uniform(0.5, 2.0, len(eom.param_names)) if eom.param_names else None
    for term, value in (("I", eom.mass_matrix(theta, params=params)),
                        ("gravity", eom.evaluate("gravity", theta=theta, params=params)),
                        ("tau", eom.inverse_dynamics(theta, dtheta, ddtheta, params=params))):
        assert np.all(np.isfinite(value)), f"{term} = {value}"


def outcome(path, rng):
    """'refused' or 'accepted'; anything but a SerialdynError propagates, warnings too."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            warnings.simplefilter("ignore", sd.PhysicalConsistencyWarning)
            chain = sd.load(path)
            check_finite(chain, rng)
    except sd.SerialdynError:
        return "refused"
    return "accepted"


def test_mutated_chain_files_raise_only_serialdyn_errors_and_give_finite_dynamics(tmp_path):
    only = os.environ.get("ROUND")
    rng = np.random.default_rng(18)
    counts = {"refused": 0, "accepted": 0}
    for k, label, suffix, content in inputs():
        if only is not None and str(k) != only:
            continue
        path = tmp_path / f"fuzz{suffix}"
        path.write_bytes(content)
        start = time.perf_counter()
        try:
            counts[outcome(path, rng)] += 1
        except Exception as error:  # noqa: BLE001 - the finding, reported with its round
            pytest.fail(f"round {k} ({label}): {type(error).__name__}: {str(error)[:300]}\n"
                        f"input: {content[:300]!r}")
        elapsed = time.perf_counter() - start
        assert elapsed < SECONDS_PER_INPUT, f"round {k} ({label}) took {elapsed:.1f} s"
    if only is None:
        # Both outcomes are common, or the mutations test nothing.
        assert counts["refused"] > 300 and counts["accepted"] > 100, counts
