"""What an outside check of the derivatives found (benchmarks/cross_check_derivatives.py and the
probes of the C and the Python surface behind it): a unit of the forward derivatives alone once
left a dispatcher unused (-Werror), and a positive definite but nearly singular I once gave
infinite accelerations with status 0."""

import numpy as np
import pytest

import serialdyn as sd
from cbuild import CC, compile_c
from random_chains import random_chain


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_the_forward_derivatives_alone_compile_cleanly(tmp_path):
    # a chain whose [dtau/dtheta, dtau/dtheta'] take the sweeps-or-straight dispatcher (6 random joints)
    eom = sd.derive(random_chain(6, np.random.default_rng(0)))
    _, source = sd.generate_c(eom, tmp_path, "fwd", functions=["forward_dynamics_derivatives"])
    compile_c([source], tmp_path / "fwd.o", ["-O0", "-c"], link=False)


@pytest.fixture(scope="module")
def feather_tip(tmp_path_factory):
    """A planar 2R arm whose second link weighs 1e-300: I(theta) is positive definite, and
    I^-1 tau overflows for a torque of 1e10."""
    eom = sd.derive(sd.planar(lengths=[1.0, 1.0], masses=[1.0, 1e-300], inertias=[0.1, 1e-300]))
    return eom, eom.compile(cache=tmp_path_factory.mktemp("serialdyn-cache"))


FEATHER_STATE = (np.array([0.1, 0.2]), np.zeros(2), np.array([0.0, 1e10]))


def test_an_overflowing_forward_dynamics_is_an_error_in_casadi(feather_tip):
    eom, _ = feather_tip
    with pytest.raises(sd.SerialdynError, match="forward_dynamics"):
        eom.forward_dynamics(*FEATHER_STATE)
    with pytest.raises(sd.SerialdynError, match="forward_dynamics"):
        eom.forward_dynamics_derivatives(*FEATHER_STATE)


@pytest.mark.parametrize("method", ["forward_dynamics", "forward_dynamics_derivatives"])
def test_an_overflowing_forward_dynamics_is_an_error_in_c(feather_tip, method):
    _, fast = feather_tip
    with pytest.raises(sd.SerialdynError, match="forward_dynamics"):
        result = getattr(fast, method)(*FEATHER_STATE)
        assert all(np.isfinite(x).all() for x in (result if isinstance(result, tuple) else (result,)))
