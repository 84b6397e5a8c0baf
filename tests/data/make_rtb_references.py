"""Reference dynamics of roboticstoolbox-python's DH robots, written to rtb_references.json.

Not run by the tests (roboticstoolbox-python is no dependency of serialdyn); rerun by hand
in a separate environment:

    python -m venv /tmp/rtb-venv && /tmp/rtb-venv/bin/pip install roboticstoolbox-python
    /tmp/rtb-venv/bin/python tests/data/make_rtb_references.py

For each robot, at a few states: ``robot.inertia(q)``, ``robot.gravload(q)`` and
``robot.rne(q, qd, qdd)``, all of ``robot.nofriction(coulomb=True, viscous=False)``.

What serialdyn reproduces of an rtb link: the rigid body (m, r, I), the reflected rotor
inertia G²·Jm (serialdyn's armature) and the viscous friction G²·B (serialdyn's viscous).
Not rtb's Coulomb friction |G|·Tc: it may differ by direction (the PUMA 560's Tc⁺ ≠ -Tc⁻),
serialdyn's is one coefficient times sign θ̇. The references therefore leave it out.

The PUMA 560 in modified DH ("puma560_modified") has no model of its own in rtb: it is
rtb's Puma560() rewritten link by link into RevoluteMDH links here (row i takes a_{i-1},
α_{i-1} of standard row i-1, and body i moves from standard frame i into modified frame i
by c = Rx(α_i) c + (a_i, 0, 0), I = Rx(α_i) I Rx(α_i)ᵀ), then evaluated by rtb's own
modified-DH rne.
"""

import datetime
import importlib.metadata
import json
import platform
from pathlib import Path

import numpy as np
import roboticstoolbox as rtb

OUT = Path(__file__).with_name("rtb_references.json")
STATES = 4


def modified(robot):
    """The same robot in modified DH: rtb links RevoluteMDH / PrismaticMDH."""
    links = []
    for i, link in enumerate(robot.links):
        previous = robot.links[i - 1] if i else None
        c, s = np.cos(link.alpha), np.sin(link.alpha)
        rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        kind = rtb.RevoluteMDH if link.isrevolute else rtb.PrismaticMDH
        placement = {"a": previous.a if previous else 0.0, "alpha": previous.alpha if previous else 0.0,
                     "offset": link.offset}
        placement["d" if link.isrevolute else "theta"] = link.d if link.isrevolute else link.theta
        links.append(kind(**placement, m=link.m, r=rx @ link.r + np.array([link.a, 0, 0]),
                          I=rx @ link.I @ rx.T, Jm=link.Jm, G=link.G, B=link.B, Tc=link.Tc))
    return rtb.DHRobot(links, name=f"{robot.name} (modified DH)", gravity=robot.gravity)


ROBOTS = {
    "puma560_standard": ("rtb.models.DH.Puma560()", lambda: rtb.models.DH.Puma560()),
    "puma560_modified": ("modified(rtb.models.DH.Puma560())", lambda: modified(rtb.models.DH.Puma560())),
    "stanford": ("rtb.models.DH.Stanford()", lambda: rtb.models.DH.Stanford()),
    "irb140": ("rtb.models.DH.IRB140()", lambda: rtb.models.DH.IRB140()),
}


def states(n, rng):
    """q, qd, qdd: the zero state, then random ones."""
    yield np.zeros(n), np.zeros(n), np.zeros(n)
    for _ in range(STATES - 1):
        yield rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)


def references(make):
    robot = make().nofriction(coulomb=True, viscous=False)
    rng = np.random.default_rng(560)
    rows = []
    for q, qd, qdd in states(robot.n, rng):
        rows.append({"q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(),
                     "inertia": robot.inertia(q).tolist(), "gravload": robot.gravload(q).tolist(),
                     "rne": robot.rne(q, qd, qdd).tolist()})
    return rows


def main():
    versions = {name: importlib.metadata.version(name)
                for name in ("roboticstoolbox-python", "spatialmath-python", "numpy")}
    data = {
        "provenance": {
            "generated_by": "tests/data/make_rtb_references.py",
            "date": datetime.date.today().isoformat(),
            "python": platform.python_version(),
            "packages": versions,
            "calls": "r = ROBOT.nofriction(coulomb=True, viscous=False); "
                     "r.inertia(q), r.gravload(q), r.rne(q, qd, qdd)",
            "robots": {key: call for key, (call, _) in ROBOTS.items()},
            "model": "rigid bodies + armature G^2 Jm + viscous G^2 B; rtb's Coulomb friction left out",
        },
        "robots": {key: references(make) for key, (_, make) in ROBOTS.items()},
    }
    OUT.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
