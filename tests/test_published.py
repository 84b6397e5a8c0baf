"""Published parameter sets load as published and reproduce their source.

examples/puma560_standard.toml, puma560_modified.toml, stanford.toml and irb140.toml carry
roboticstoolbox-python's numbers (Puma560(), Stanford(), IRB140()). Their mass matrix,
gravity torque and inverse dynamics equal rtb's inertia(), gravload() and rne() to 1e-12
at the states of tests/data/rtb_references.json (written by make_rtb_references.py, whose
docstring says which of rtb's motor and friction terms serialdyn's model reproduces).
The same files agree with Pinocchio in test_dh.py.
"""

import json
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import serialdyn as sd
from serialdyn.descriptions.files import from_dict, tomllib

ROOT = Path(__file__).parent.parent
REFERENCES = json.loads((ROOT / "tests" / "data" / "rtb_references.json").read_text())

# The bodies whose published inertia breaks the triangle inequality.
UNPHYSICAL = {
    "puma560_standard": ["links[0].inertia", "links[2].inertia"],
    "puma560_modified": ["links[0].inertia", "links[2].inertia"],
    "stanford": ["links[4].inertia"],
    "irb140": [],
}


def load(robot, **options):
    """The example chain and the warnings its loading gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = sd.load(ROOT / "examples" / f"{robot}.toml", **options)
    return chain, caught


@pytest.fixture(scope="module", params=sorted(REFERENCES["robots"]))
def published(request):
    chain, _ = load(request.param)
    return request.param, sd.derive(chain)


def relative(ours, theirs):
    theirs = np.asarray(theirs)
    return np.max(np.abs(ours - theirs)) / np.max(np.abs(theirs))


def test_references_say_where_they_come_from():
    provenance = REFERENCES["provenance"]
    assert provenance["packages"]["roboticstoolbox-python"] == "1.5.0"
    assert "rne(q, qd, qdd)" in provenance["calls"] and provenance["date"]
    assert provenance["generated_by"] == "tests/data/make_rtb_references.py"
    assert (ROOT / provenance["generated_by"]).is_file()


def test_mass_matrix_gravity_and_torques_are_rtbs(published):
    robot, eom = published
    states = REFERENCES["robots"][robot]
    assert len(states) >= 4
    for state in states:
        q, qd, qdd = (np.array(state[key]) for key in ("q", "qd", "qdd"))
        assert relative(eom.mass_matrix(q), state["inertia"]) <= 1e-12, (robot, "inertia", q)
        assert relative(eom.evaluate("gravity", theta=q), state["gravload"]) <= 1e-12, (robot, "gravload", q)
        assert relative(eom.inverse_dynamics(q, qd, qdd), state["rne"]) <= 1e-12, (robot, "rne", q)


def test_the_comparison_can_fail(published):
    """The references resolve a change far below the published digits: link 2's mass by 1e-9."""
    robot, _ = published
    state = REFERENCES["robots"][robot][1]
    data = tomllib.loads((ROOT / "examples" / f"{robot}.toml").read_text())
    data["links"][1]["mass"] *= 1 + 1e-9
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sd.PhysicalConsistencyWarning)
        other = sd.derive(from_dict(data))
    tau = other.inverse_dynamics(*(np.array(state[key]) for key in ("q", "qd", "qdd")))
    assert relative(tau, state["rne"]) > 1e-12


@pytest.mark.parametrize("robot", sorted(UNPHYSICAL))
def test_published_inertias_that_break_the_triangle_inequality_warn(robot):
    _, caught = load(robot)
    warned = [str(w.message).split(":")[0] for w in caught if issubclass(w.category, sd.PhysicalConsistencyWarning)]
    assert warned == UNPHYSICAL[robot]
    for w in caught:
        assert "violate the triangle inequality" in str(w.message) and "strict=True" in str(w.message)
        assert w.filename == __file__, "the warning names the user's call, not serialdyn's code"


@pytest.mark.parametrize("robot", sorted(UNPHYSICAL))
def test_strict_refuses_them(robot):
    if not UNPHYSICAL[robot]:
        assert load(robot, strict=True)[0].n == 6
        return
    first = UNPHYSICAL[robot][0].replace("[", r"\[").replace("]", r"\]")
    with pytest.raises(sd.SerialdynError, match=rf"{first}: principal moments .* violate the triangle inequality.*strict=True"):
        load(robot, strict=True)


def test_the_warning_names_the_moments_and_the_rule():
    _, caught = load("puma560_standard")
    assert str(caught[1].message).startswith(
        "links[2].inertia: principal moments [0.0125, 0.066, 0.086] violate the triangle inequality "
        "of a rigid body: the largest, 0.086, exceeds the sum of the other two, 0.0785")


def test_puma_link_1_is_massless_with_its_axial_moment():
    """rtb's PUMA 560 link 1: m = 0, I_yy = 0.35 about frame 1's y, which is joint 1's axis."""
    chain, _ = load("puma560_standard")
    assert float(chain.bodies[0].mass) == 0.0
    axis = np.array(ca.DM(chain.joints[0].axis)).reshape(3)
    assert axis @ np.array(ca.DM(chain.bodies[0].inertia)) @ axis == pytest.approx(0.35, rel=1e-15)


def test_irb140_wrist_is_massless():
    chain, _ = load("irb140")
    assert [float(b.mass) for b in chain.bodies[3:]] == [0.0, 0.0, 0.0]
    I = sd.derive(chain).mass_matrix(np.full(6, 0.3))
    assert np.all(I[5] == 0.0) and np.all(np.isfinite(I))
