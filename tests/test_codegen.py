"""The generated C: compiled strictly and with sanitizers, against the symbolic terms and
Pinocchio, from several threads, checked with nm, linked two robots to a program, and the
computed-torque example built and run.

Every robot is generated and compiled once per session, all into one shared object.
"""

import ctypes
import datetime
import platform
import re
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from cbuild import CC, LIBM, SANITIZE, Library, compile_c, driver, run_driver, symbols
from pin_oracle import EXAMPLE_ROBOTS, Oracle, assert_agrees, random_states
from random_chains import random_chain
from test_newton_euler import assert_close, chain_for

import serialdyn as sd
from serialdyn.c.statements import TRIG_SOURCE
from serialdyn.c.codegen import FUNCTIONS
from serialdyn.mechanics.terms import TERMS

PANDA = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"
XARM = EXAMPLE_ROBOTS / "xarm_description/urdf/xarm7.urdf"
EXAMPLE = Path(__file__).parent.parent / "examples" / "panda_controller"
CONTRACT = [   # the C section of the contract, for a robot named panda
    "int panda_mass_matrix(const double *theta, const double *params, double *I);",
    "int panda_inverse_dynamics(const double *theta, const double *dtheta, const double *ddtheta, "
    "const double *params, double *tau);",
    "int panda_gravity(const double *theta, const double *params, double *g);",
    "int panda_coriolis(const double *theta, const double *dtheta, const double *params, double *c);",
    "int panda_forward_dynamics(const double *theta, const double *dtheta, const double *tau, "
    "const double *params, double *ddtheta);",
]


class Robot:
    def __init__(self, name, chain, params=None, **options):
        self.name, self.chain, self.options = name, chain, options
        self.eom = sd.derive(chain)
        self.params = None if params is None else np.array([params[k] for k in self.eom.param_names])


def robots():
    planar = {**{f"a{i}": 0.3 + 0.1 * i for i in (1, 2, 3)}, **{f"m{i}": 1.0 + i for i in (1, 2, 3)},
              **{f"I{i}": 0.05 * i for i in (1, 2, 3)}, "g": 9.81}
    return [
        Robot("panda", sd.from_urdf(PANDA, tip="panda_hand"), batch=True),
        Robot("panda_lagrange", sd.from_urdf(PANDA, tip="panda_hand"), formulation="lagrange"),
        Robot("panda_loops", sd.from_urdf(PANDA, tip="panda_hand"), loops=True, batch=True),
        Robot("xarm", sd.from_urdf(XARM)),
        Robot("planar", sd.planar(3), planar),
        Robot("random", chain_for(2)),   # prismatic joints, a -z axis, friction and armature
        Robot("random_loops", chain_for(2), loops=True),
        Robot("random_lagrange_loops", chain_for(2), formulation="lagrange", loops=True),
        # one joint, no gravity: functions of nothing but constants, loops of one column
        Robot("wheel", sd.planar(lengths=[1.0], masses=[2.0], inertias=[0.1], gravity=0.0), loops=True, batch=True),
    ]


@pytest.fixture(scope="session")
def build(tmp_path_factory):
    """Every robot generated, compiled to an object (-O2, -fPIC, strict) and linked into one
    shared object; returns (directory, {name: Robot}, {name: Library})."""
    directory = tmp_path_factory.mktemp("c")
    table = {robot.name: robot for robot in robots()}
    for robot in table.values():
        robot.paths = sd.generate_c(robot.eom, directory, robot.name, **robot.options)
    with ThreadPoolExecutor(2) as pool:
        objects = list(pool.map(lambda r: compile_c([r.paths[1]], directory / f"{r.name}.o",
                                                    ["-O2", "-fPIC", "-c"], link=False), table.values()))
    shared = compile_c(objects, directory / "robots.so", ["-shared"])
    libraries = {name: Library(shared, name, robot.eom, robot.params) for name, robot in table.items()}
    return directory, table, libraries


def states(robot, count=3, seed=0):
    return random_states(np.random.default_rng(seed), robot.eom.n, count)


@pytest.mark.parametrize("name", ["panda", "panda_lagrange", "panda_loops", "xarm", "planar", "random",
                                  "random_loops", "random_lagrange_loops", "wheel"])
def test_every_function_matches_the_lagrangian_terms(build, name):
    """The C of each formulation against the core's Euler-Lagrange expressions (CasADi)."""
    _, table, libraries = build
    robot, library = table[name], libraries[name]
    for theta, dtheta, ddtheta, tau in states(robot):
        given = {"theta": theta, "dtheta": dtheta, "ddtheta": ddtheta, "tau": tau}
        for suffix, (term, _, _) in FUNCTIONS.items():
            args = {x: given[x] for x in TERMS[term]}
            expected = robot.eom.evaluate(term, **args, params=robot.params)
            assert_close(library(suffix, *args.values(), params=robot.params), expected)


@pytest.mark.parametrize("name", ["panda", "panda_loops", "xarm", "random"])
def test_every_function_matches_pinocchio(build, name):
    _, table, libraries = build
    robot = table[name]
    oracle = (Oracle.from_chain(robot.chain) if name == "random"
              else Oracle.from_urdf(PANDA if name.startswith("panda") else XARM,
                                    "panda_hand" if name.startswith("panda") else "link7"))
    assert_agrees(libraries[name], oracle, states(robot, seed=1))


def test_forward_dynamics_inverts_inverse_dynamics(build):
    _, table, libraries = build
    for name in ("panda", "panda_loops", "random"):
        for theta, dtheta, ddtheta, _ in states(table[name], seed=2):
            tau = libraries[name]("inverse_dynamics", theta, dtheta, ddtheta)
            assert_close(libraries[name]("forward_dynamics", theta, dtheta, tau), ddtheta, 1e-10)


def test_forward_dynamics_returns_1_and_leaves_ddtheta_when_I_is_not_positive_definite(build):
    """The tip massless (I singular) or every body: status 1, the output as it was."""
    _, table, libraries = build
    names = table["planar"].eom.param_names
    pointer = ctypes.POINTER(ctypes.c_double)
    for massless in ("m3", "I3"), ("m1", "m2", "m3", "I1", "I2", "I3"):
        params = np.array([0.0 if name in massless else 1.0 for name in names])
        state, out = np.full(3, 0.5), np.full(3, 7.0)
        args = [a.ctypes.data_as(pointer) for a in (state, state, state, params, out)]
        assert libraries["planar"].dll.planar_forward_dynamics(*args) == 1
        np.testing.assert_array_equal(out, [7.0, 7.0, 7.0])


def test_batch_functions_equal_one_call_per_state(build):
    _, table, libraries = build
    for name in ("panda", "panda_loops"):
        library, rng = libraries[name], np.random.default_rng(3)
        for suffix, (term, _, _) in FUNCTIONS.items():
            inputs = [rng.uniform(-1.0, 1.0, (5, 7)) for _ in TERMS[term]]
            batched = library(suffix, *inputs, batch=True)
            single = np.array([library(suffix, *(x[k] for x in inputs)) for k in range(5)])
            assert np.array_equal(batched, single), suffix


def test_threads_calling_at_once_get_identical_results(build):
    """ctypes releases the GIL: eight threads run the C at the same time, on shared inputs."""
    _, _, libraries = build
    library = libraries["panda"]
    inputs = np.random.default_rng(4).uniform(-2.0, 2.0, (200, 3, 7))
    work = [("inverse_dynamics", 3), ("mass_matrix", 1), ("forward_dynamics", 3), ("coriolis_matrix", 2)]

    def run(_):
        return [[library(suffix, *x[:count]) for x in inputs] for suffix, count in work]

    serial = run(None)
    start = threading.Barrier(8)
    with ThreadPoolExecutor(8) as pool:
        results = list(pool.map(lambda k: (start.wait(), run(k))[1], range(8)))
    for result in results:
        for ours, theirs in zip(result, serial):
            assert all(np.array_equal(a, b) for a, b in zip(ours, theirs))


def test_nm_no_allocation_no_writable_data_every_symbol_prefixed(build):
    directory, table, _ = build
    for name in table:
        listed = symbols(directory / f"{name}.o")
        assert not [s for kind, s in listed if kind in "DdBbGgSsC"], f"{name}: writable data"
        undefined = {s for kind, s in listed if kind == "U"}
        assert undefined <= LIBM and not undefined & {"malloc", "calloc", "realloc", "free"}, undefined
        exported = [s for kind, s in listed if kind == "T"]
        assert exported and all(s.startswith(f"{name}_") for s in exported), exported


def test_two_robots_link_into_one_c_and_one_cxx_program(build, tmp_path):
    directory, _, _ = build
    main = tmp_path / "main.c"
    main.write_text('#include <stdio.h>\n#include "panda.h"\n#include "planar.h"\n\nint main(void)\n{\n'
                    "    double q[panda_NDOF] = {0}, g[panda_NDOF], p[planar_NPARAM] = {0}, gp[planar_NDOF];\n"
                    "    p[planar_PARAM_m1] = 1.0; p[planar_PARAM_a1] = 2.0; p[planar_PARAM_g] = 3.0;\n"
                    "    if (panda_gravity(q, NULL, g) || planar_gravity(q, p, gp)) return 1;\n"
                    '    printf("%.17g %.17g\\n", g[1], gp[0]);\n    return 0;\n}\n')
    objects = [directory / "panda.o", directory / "planar.o"]
    program = compile_c([main, *objects], tmp_path / "two", [f"-I{directory}", "-O2"])
    out = subprocess.run([str(program)], capture_output=True, text=True, check=True).stdout.split()
    panda = sd.derive(sd.from_urdf(PANDA, tip="panda_hand")).evaluate("gravity", theta=np.zeros(7))
    assert float(out[0]) == pytest.approx(panda[1], rel=1e-12)
    assert float(out[1]) == pytest.approx(0.5 * 1.0 * 2.0 * 3.0, rel=1e-12)   # m1 g a1 / 2, the seed's dV/dtheta1
    cxx = subprocess.run(["c++", "-std=c++11", "-Wall", "-Wextra", "-pedantic", "-Werror", "-x", "c++",
                          f"-I{directory}", "-o", str(tmp_path / "two++"), str(main), "-x", "none",
                          *map(str, objects), "-lm"], capture_output=True, text=True)
    assert cxx.returncode == 0, cxx.stderr


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="AVX is x86's")
def test_with_avx_i_and_c_ask_gcc_for_scalar_code_and_still_compile_strictly(build, tmp_path):
    """SD_SCALAR: GCC's SLP vectorizer off for I and C (and the parts of a long C) under AVX only."""
    directory, _, _ = build
    source = directory / "xarm.c"
    expanded = {flag: subprocess.run([CC, "-E", *flag.split(), str(source)], capture_output=True, text=True,
                                     check=True).stdout for flag in ("-O2", "-O3 -mavx2 -mfma")}
    assert 'optimize("no-tree-slp-vectorize")' not in expanded["-O2"]
    marked = re.findall(r'optimize\("no-tree-slp-vectorize"\)\)\)\s*(?:static void|int) (\w+)\(', expanded["-O3 -mavx2 -mfma"])
    assert "xarm_mass_matrix" in marked and "xarm_coriolis_matrix" in marked
    assert any(name.startswith("xarm_coriolis_matrix_part") for name in marked)
    assert not {"xarm_inverse_dynamics", "xarm_bias", "xarm_gravity"} & set(marked)
    compile_c([source], tmp_path / "xarm.o", ["-O3", "-mavx2", "-mfma", "-c"], link=False)


@pytest.mark.parametrize("name", ["panda", "panda_loops", "planar", "random"])
def test_sanitized_build_agrees(build, name, tmp_path):
    """-fsanitize=address,undefined: no stack overflow of the work arrays, no undefined behaviour."""
    directory, table, libraries = build
    robot = table[name]
    source = tmp_path / "driver.c"
    source.write_text(driver(name, robot.eom))
    program = compile_c([source, robot.paths[1]], tmp_path / "driver", [f"-I{directory}", *SANITIZE])
    cases = [s for s in states(robot, seed=5)]
    printed = run_driver(program, robot.eom, cases, robot.params if robot.params is not None else [])
    for values, (theta, dtheta, ddtheta, tau) in zip(printed, cases):
        given, expected = {"theta": theta, "dtheta": dtheta, "ddtheta": ddtheta, "tau": tau}, []
        for suffix, (term, _, _) in FUNCTIONS.items():
            out = libraries[name](suffix, *(given[x] for x in TERMS[term]), params=robot.params)
            expected.extend(np.ravel(out, order="F"))
        assert_close(values, np.array(expected))


def test_header_declares_the_contract(build):
    directory, table, _ = build
    header = re.sub(r"\s+", " ", (directory / "panda.h").read_text())
    for prototype in CONTRACT:
        assert prototype in header
    assert "#define panda_NDOF 7 " in header and "#define panda_NPARAM 0 " in header
    planar = (directory / "planar.h").read_text()
    names = table["planar"].eom.param_names
    assert re.findall(r"#define planar_PARAM_(\w+) (\d+)", planar) == [(p, str(k)) for k, p in enumerate(names)]
    assert f"parameters (params[k] in this order): {', '.join(names)}" in planar


def test_code_is_readable_and_says_where_it_comes_from(build):
    directory, table, _ = build
    source = (directory / "panda.c").read_text()
    for line in [sd.__version__, str(PANDA), datetime.date.today().isoformat()]:
        assert line in source.split("*/")[0]
    for suffix in FUNCTIONS:
        assert re.search(rf"\* +panda_{suffix} +\d+\n", source), suffix
    assert TRIG_SOURCE in source
    for function in re.split(r"\n(?=int |static )", source.replace(TRIG_SOURCE, "")):
        # sin and cos only of joint angles, one call per angle and function (sd_sincos2 or
        # sd_sincos when both are read), into locals named after the joint (or, in a function
        # split into parts, into its work array for the parts; for two states at once,
        # c/lanes.py, of the second state's too: theta[7 + j])
        calls = re.findall(r"\b(sd_sincos2|sd_sincos|sd_sin|sd_cos|sin|cos)\(([^)]*)\)", function)
        angles = [x for name, args in calls for x in args.split(", ")[:2 if name == "sd_sincos2" else 1]]
        assert all(re.fullmatch(r"theta\[(7 \+ )?\d\]", x) for x in angles) and len(set(angles)) == len(angles), calls
        named = re.findall(r"const double ([cs])_panda_joint(\d) = sd_(sin|cos)\(theta\[(\d)\]\);", function)
        assert all(kind == f[0] and int(joint) == int(k) + 1 for kind, joint, f, k in named), named
        pairs = re.findall(r"sd_sincos\(theta\[(\d)\], &s_panda_joint(\d), &c_panda_joint(\d)\);", function)
        for k0, k1, *names in re.findall(r"sd_sincos2\(theta\[(\d)\], theta\[(\d)\], &s_panda_joint(\d), "
                                         r"&c_panda_joint(\d), &s_panda_joint(\d), &c_panda_joint(\d)\);", function):
            pairs += [(k0, *names[:2]), (k1, *names[2:])]
        assert all(int(k) + 1 == int(s) == int(c) for k, s, c in pairs), pairs
        if calls:
            assert re.search(r"\b[cs]_panda_joint\d\b", function)
    assert re.search(r"\(-s_j\d\)", (directory / "random.c").read_text())   # sin(-theta) of a -z axis


def test_bad_arguments_raise_serialdyn_errors(build, tmp_path):
    eom = build[1]["planar"].eom
    for kwargs, field in [({"name": "my-robot"}, "name"), ({"name": "3r"}, "name"),
                          ({"formulation": "newton"}, "formulation"), ({"functions": ["nope"]}, "functions"),
                          ({"functions": "mass_matrix"}, "functions"), ({"functions": []}, "functions"),
                          # "no" had emitted the batches, the loops: a string read by its truthiness
                          ({"batch": "no"}, "batch: 'no' is not a flag"), ({"loops": "no"}, "loops: 'no' is not a flag"),
                          ({"batch": 1}, "batch: 1 is not a flag")]:
        arguments = {"name": "ok", **kwargs}
        with pytest.raises(sd.SerialdynError, match=field):
            sd.generate_c(eom, tmp_path, **arguments)
    with pytest.raises(sd.SerialdynError, match="eom"):
        sd.generate_c("planar", tmp_path, "ok")
    assert not list(tmp_path.iterdir())


def test_example_controller_tracks_the_reference(tmp_path):
    result = subprocess.run(["make", "-C", str(EXAMPLE), f"BUILD={tmp_path}", f"PYTHON={sys.executable}",
                             f"SERIALDYN={sys.executable} -m serialdyn.cli", "run"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    errors = [float(x) for x in re.findall(r"^ +[\d.]+ +([\d.e+-]+)$", result.stdout, re.M)]
    assert errors[0] == pytest.approx(0.05) and len(errors) == 11
    final = float(re.search(r"last second: ([\d.e+-]+) rad", result.stdout).group(1))
    assert final < 1e-3 and max(errors[2:]) < 1e-3


@pytest.mark.slow
def test_64_links_compile_at_O2_in_under_two_minutes_and_agree_with_pinocchio(tmp_path):
    chain = random_chain(64, np.random.default_rng(64))
    eom = sd.derive(chain)
    paths = sd.generate_c(eom, tmp_path, "long")
    start = time.perf_counter()
    shared = compile_c([paths[1]], tmp_path / "long.so", ["-O2", "-fPIC", "-shared"])
    elapsed = time.perf_counter() - start
    assert elapsed < 120, f"{elapsed:.0f} s"
    assert_agrees(Library(shared, "long", eom), Oracle.from_chain(chain),
                  random_states(np.random.default_rng(6), 64, 1), rtol=1e-9)
