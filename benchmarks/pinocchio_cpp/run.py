"""Pinocchio C++ peer benchmark: export models, build pin_bench, check it, time it.

Use from another benchmark script::

    import importlib.util, pathlib
    spec = importlib.util.spec_from_file_location(
        "pin_run", pathlib.Path("benchmarks/pinocchio_cpp/run.py"))
    pin_run = importlib.util.module_from_spec(spec); spec.loader.exec_module(pin_run)
    res = pin_run.measure(["panda", "ur5"], "-O3 -march=native")
    res["panda"]["rnea"]["median_ns"]

or from the shell::

    python3 benchmarks/pinocchio_cpp/run.py --flags "-O3 -march=native" --flags "-O2"

The C++ side (pin_bench.cpp) is compiled from Pinocchio's headers only and
rebuilds each model from a plain-text file written here with the ``pin``
wheel, so nothing crosses between the -march=native build and the wheel's
precompiled libraries (whose pinocchio::Data layout differs).
"""

from __future__ import annotations

import argparse
import fcntl
import hashlib
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
BUILD = HERE / "build"
MODELS = BUILD / "models"

ALGORITHMS = (
    "rnea",
    "crba",
    "computeGeneralizedGravity",
    "nonLinearEffects",
    "aba",
    "computeCoriolisMatrix",
    "computeJointTorqueRegressor",
)
# timed and checked only on a model exported with its tip frame (export_model(name, frame))
FRAME_ALGORITHMS = ("framePlacement", "computeFrameJacobian", "frameClassicalAcceleration")

# name -> (URDF path under example-robot-data's robots/, joints to lock at neutral)
ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", ["panda_finger_joint1", "panda_finger_joint2"]),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", []),
    # Kinova JACO2 6-DOF spherical-wrist arm (j2s6s200), the only Kinova arm
    # shipped; joints 1, 4 and 6 are continuous: nq = 9, nv = 6.
    "kinova": ("kinova_description/robots/kinova.urdf", []),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", []),
    # Unitree Z1 as its URDF has it: 6 arm joints + the gripper joint = 7 DOF.
    "z1": ("z1_description/urdf/z1.urdf", []),
    # Unitree Z1 with the gripper locked: the 6-DOF arm.
    "z1_arm": ("z1_description/urdf/z1.urdf", ["jointGripper"]),
}
DEFAULT_ROBOTS = ("panda", "ur5", "kinova", "xarm7", "z1")

CHECK_STATES = 5
CHECK_SEED = 12345
CHECK_TOL = 1e-12


# ----------------------------------------------------------------- models

def robots_dir() -> Path:
    import pinocchio

    p = Path(pinocchio.__file__).resolve()
    for parent in p.parents:
        if parent.name == "cmeel.prefix":
            d = parent / "share" / "example-robot-data" / "robots"
            if d.is_dir():
                return d
    raise RuntimeError("example-robot-data robots/ not found (pip install example-robot-data)")


def wheel_model(name: str):
    """The robot's pinocchio.Model from the wheel's URDF parser, reduced."""
    import pinocchio as pin

    urdf, locked = ROBOTS[name]
    model = pin.buildModelFromUrdf(str(robots_dir() / urdf))
    if locked:
        ids = [model.getJointId(j) for j in locked]
        if any(i >= model.njoints for i in ids):
            raise RuntimeError(f"{name}: joint to lock not found among {list(model.names)}")
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    model.name = name
    return model


def _f(x) -> str:
    return repr(float(x))  # shortest string that round-trips exactly


def model_text(model, frame=None) -> str:
    """Plain-text form of a serial/tree model that pin_bench.cpp rebuilds, with the frame
    named `frame` (its parent joint and placement) if given."""
    lines = ["serialdyn-pinocchio-model 1", f"name {model.name}"]
    g = model.gravity
    lines.append("gravity " + " ".join(_f(x) for x in list(g.linear) + list(g.angular)))
    lines.append(f"njoints {model.njoints - 1}")
    for i in range(1, model.njoints):
        j = model.joints[i]
        typ = j.shortname()
        if typ in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned",
                   "JointModelPrismaticUnaligned"):
            axis = list(j.extract().axis)
        else:
            axis = [0.0, 0.0, 0.0]
        M = model.jointPlacements[i]
        Y = model.inertias[i]
        arm = model.armature[j.idx_v: j.idx_v + j.nv]
        fields = ["joint", str(i), str(model.parents[i]), model.names[i], typ]
        fields += [_f(x) for x in axis]
        fields += [_f(x) for x in M.rotation.reshape(-1)]  # row-major
        fields += [_f(x) for x in M.translation]
        fields += [_f(Y.mass)] + [_f(x) for x in Y.lever]
        fields += [_f(x) for x in Y.inertia.reshape(-1)]  # about the COM, row-major
        fields += [str(j.nv)] + [_f(x) for x in arm]
        lines.append(" ".join(fields))
    if frame is not None:
        f = model.frames[model.getFrameId(frame)]
        if f.name != frame:
            raise KeyError(f"{model.name}: no frame {frame!r}")
        lines.append(" ".join(["frame", frame, str(f.parentJoint)]
                              + [_f(x) for x in f.placement.rotation.reshape(-1)]
                              + [_f(x) for x in f.placement.translation]))
    lines.append("end")
    return "\n".join(lines) + "\n"


def export_model(name: str, frame=None) -> Path:
    MODELS.mkdir(parents=True, exist_ok=True)
    path = MODELS / (f"{name}.txt" if frame is None else f"{name}-{frame}.txt")
    text = model_text(wheel_model(name), frame)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path


# ----------------------------------------------------------------- build

def _norm_flags(flags) -> list[str]:
    if isinstance(flags, str):
        return shlex.split(flags)
    return list(flags)


def _compiler_version() -> str:
    cxx = os.environ.get("CXX", "g++")
    return subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout


def build(flags) -> Path:
    """Path of pin_bench compiled with `flags`; compiles (minutes) only if not cached."""
    flags = _norm_flags(flags)
    h = hashlib.sha256()
    for part in (json.dumps(flags), (HERE / "pin_bench.cpp").read_text(),
                 (HERE / "build.sh").read_text(), _compiler_version()):
        h.update(part.encode())
    tag = re.sub(r"[^A-Za-z0-9]+", "", "".join(flags)) or "noflags"
    out = BUILD / f"{tag}-{h.hexdigest()[:10]}" / "pin_bench"
    if out.exists():
        return out
    BUILD.mkdir(parents=True, exist_ok=True)
    # one compile at a time, even across processes (each needs ~4.5 GB)
    with open(BUILD / ".compile.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not out.exists():
            out.parent.mkdir(parents=True, exist_ok=True)
            log = out.parent / "build.log"
            with open(log, "w") as f:
                res = subprocess.run(["bash", str(HERE / "build.sh"), str(out), *flags],
                                     stdout=f, stderr=subprocess.STDOUT)
            if res.returncode != 0:
                tail = "".join(log.read_text().splitlines(True)[-30:])
                raise RuntimeError(f"build.sh failed ({res.returncode}), see {log}:\n{tail}")
    return out


# ----------------------------------------------------------------- check

def check(binary: Path, name: str, n_states: int = CHECK_STATES, seed: int = CHECK_SEED,
          tol: float = CHECK_TOL, verbose: bool = False, frame=None) -> dict:
    """Compares pin_bench's rebuilt model against the wheel on random states.

    Every algorithm's output must agree with the wheel's to `tol`, scaled by
    max(1, largest entry of the wheel's result). Returns {algorithm: max
    abs error}; raises AssertionError on a mismatch.
    """
    import numpy as np
    import pinocchio as pin

    model = wheel_model(name)
    data = model.createData()
    res = subprocess.run([str(binary), "check", str(export_model(name, frame)), str(n_states), str(seed)],
                         capture_output=True, text=True, check=True)
    out = json.loads(res.stdout)
    assert (out["nq"], out["nv"]) == (model.nq, model.nv), (name, out["nq"], out["nv"])
    checked = ALGORITHMS + (FRAME_ALGORITHMS if frame is not None else ())
    errors = {a: 0.0 for a in checked}
    for st in out["states"]:
        q, v, a, tau = (np.array(st[k]) for k in ("q", "v", "a", "tau"))
        assert abs(pin.normalize(model, q) - q).max() < 1e-12, "C++ q is not a valid configuration"
        ref = {
            "rnea": pin.rnea(model, data, q, v, a),
            # the Python binding returns the full symmetric M; C++ fills the upper triangle
            "crba": np.triu(pin.crba(model, data, q)),
            "computeGeneralizedGravity": pin.computeGeneralizedGravity(model, data, q),
            "nonLinearEffects": pin.nonLinearEffects(model, data, q, v),
            "aba": pin.aba(model, data, q, v, tau),
            "computeCoriolisMatrix": pin.computeCoriolisMatrix(model, data, q, v),
            "computeJointTorqueRegressor": pin.computeJointTorqueRegressor(model, data, q, v, a).copy(),
        }
        if frame is not None:
            ref.update(frame_outputs(model, data, model.getFrameId(frame), q, v))
        for alg in checked:
            got = np.array(st[alg])
            if alg == "crba":
                got = np.triu(got)
            want = np.array(ref[alg])
            err = float(np.abs(got - want).max())
            scale = max(1.0, float(np.abs(want).max()))
            errors[alg] = max(errors[alg], err)
            if verbose:
                print(f"{name} {alg}: C++ {got.reshape(-1)[:3]} wheel {want.reshape(-1)[:3]} "
                      f"max|diff| {err:.2e}", file=sys.stderr)
            if not err <= tol * scale:
                raise AssertionError(f"{name} {alg}: C++ and wheel differ by {err:.3e} "
                                     f"(scale {scale:.3g}, tol {tol:g})")
    return errors


def frame_outputs(model, data, fid, q, v) -> dict:
    """The wheel's values of pin_bench's frame algorithms: the frame's homogeneous placement,
    its LOCAL_WORLD_ALIGNED Jacobian ([linear; angular] rows) and classical acceleration at
    zero joint acceleration ([linear; angular])."""
    import numpy as np
    import pinocchio as pin

    pin.forwardKinematics(model, data, q)
    placement = pin.updateFramePlacement(model, data, fid).homogeneous.copy()
    jacobian = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED).copy()
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    acceleration = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
    return {"framePlacement": placement, "computeFrameJacobian": jacobian,
            "frameClassicalAcceleration": acceleration}


# ----------------------------------------------------------------- measure

def measure(robot_names, flags, n: int = 1000, reps: int = 30, seed: int = 1,
            verify: bool = True, raw: bool = False, frames=None) -> dict:
    """Times Pinocchio's C++ algorithms compiled with `flags`.

    robot_names: names from ROBOTS (e.g. ["panda", "ur5"]).
    flags: compiler flags under test, a string ("-O3 -march=native") or a list.
    Each timing is a batch of `n` precomputed random states, repeated `reps`
    times (thread CPU time); returns
    {robot: {algorithm: {"median_ns": float, "min_ns": float}}}, ns per call
    (with `raw`, each algorithm also has "samples_ns": every batch's ns per call).
    frames: {robot: frame name}; a robot named there is exported with that frame, and
    FRAME_ALGORITHMS are timed (and checked) on it too.
    The first call for a set of flags compiles pin_bench (minutes); with
    `verify`, each robot's rebuilt model is checked once per binary against
    the wheel (see check()).
    """
    robot_names = list(robot_names)
    unknown = [r for r in robot_names if r not in ROBOTS]
    if unknown:
        raise KeyError(f"unknown robots {unknown}; known: {sorted(ROBOTS)}")
    binary = build(flags)
    args = [str(binary), "bench", "--n", str(n), "--reps", str(reps), "--seed", str(seed)]
    frames = frames or {}
    for r in robot_names:
        path = export_model(r, frames.get(r))
        if verify:
            stamp = binary.parent / f"checked-{r}-{hashlib.sha256(path.read_bytes()).hexdigest()[:10]}"
            if not stamp.exists():
                check(binary, r, frame=frames.get(r))
                stamp.write_text("ok\n")
        args.append(f"{r}={path}")
    if raw:
        args.append("--raw")
    res = subprocess.run(args, capture_output=True, text=True, check=True)
    return json.loads(res.stdout)


def info(flags) -> dict:
    """Build facts of the binary for `flags` (sizeof(Data), Eigen alignment, ...)."""
    res = subprocess.run([str(build(flags)), "info"], capture_output=True, text=True, check=True)
    return json.loads(res.stdout)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(DEFAULT_ROBOTS), choices=sorted(ROBOTS))
    ap.add_argument("--flags", action="append",
                    help='compiler flags, repeatable (default: "-O3 -march=native" and "-O2")')
    ap.add_argument("--n", type=int, default=1000, help="states per batch")
    ap.add_argument("--reps", type=int, default=30, help="batches per algorithm")
    ap.add_argument("--check", action="store_true",
                    help="only compare the C++ models with the wheel, verbosely")
    args = ap.parse_args(argv)
    flag_sets = args.flags or ["-O3 -march=native", "-O2"]
    if args.check:
        for fl in flag_sets:
            b = build(fl)
            print(json.dumps({"flags": fl, **info(fl)}))
            for r in args.robots:
                errs = check(b, r, verbose=True)
                print(json.dumps({"flags": fl, "robot": r, "max_abs_error": errs}))
        return 0
    results = {fl: measure(args.robots, fl, n=args.n, reps=args.reps) for fl in flag_sets}
    print(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
