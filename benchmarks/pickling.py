"""Pickling the Panda: bytes and milliseconds of each way to send a model to another process.

    python benchmarks/pickling.py [--reps 21]

Chain: serialdyn's pickle (every SX of the chain in one SX.serialize) against CasADi's own
pickle context (a StringSerializer shared by the SX of one pickle.dumps). Equations of
motion: serialdyn's pickle (the chain; the receiver derives again), and what sending the
derived terms instead would cost, serialised in one SX.serialize or by one StringSerializer.
Compiled object: its equations and the path of its library (compiled first if not cached).
Times are thread CPU time, median and minimum over --reps runs.
"""

import argparse
import importlib.metadata
import pickle
import statistics
import time

import casadi as ca

import serialdyn as sd

TERMS = ("I", "h", "gamma", "gravity", "C", "friction", "tau", "T", "V", "forward_dynamics_expr")


def panda_urdf():
    robots = importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")
    return robots / "panda_description/urdf/panda.urdf"


def timed(function, reps):
    """(median ms, min ms, the last result)."""
    times = []
    for _ in range(reps):
        start = time.thread_time()
        result = function()
        times.append((time.thread_time() - start) * 1e3)
    return statistics.median(times), min(times), result


def derived(eom):
    for name in TERMS:
        getattr(eom, name)
    return eom


def casadi_context(chain):
    with ca.global_pickle_context():
        return pickle.dumps(dict(vars(chain)))


def from_casadi_context(data):
    with ca.global_unpickle_context():
        return pickle.loads(data)


def one_serialize(leaves):
    return ca.vertcat(*(ca.vec(x) for x in leaves)).serialize()


def string_serializer(leaves):
    serializer = ca.StringSerializer()
    serializer.pack(leaves)
    return serializer.encode()


def row(what, data, dump, load):
    print(f"| {what} | {len(data) / 1e3:.1f} | {dump[0]:.2f} ({dump[1]:.2f}) | {load[0]:.2f} ({load[1]:.2f}) |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=21)
    reps = parser.parse_args().reps
    chain = sd.from_urdf(panda_urdf(), tip="panda_hand")
    print("| what | kB | dump ms, median (min) | load ms, median (min) |\n| --- | --- | --- | --- |")
    *dump, data = timed(lambda: pickle.dumps(chain), reps)
    row("chain, serialdyn's pickle", data, dump, timed(lambda: pickle.loads(data), reps)[:2])
    *dump, data = timed(lambda: casadi_context(chain), reps)
    row("chain, CasADi's pickle context", data, dump, timed(lambda: from_casadi_context(data), reps)[:2])
    eom = derived(sd.derive(chain))
    *dump, data = timed(lambda: pickle.dumps(eom), reps)
    row("equations of motion, serialdyn's pickle: load and derive every term", data, dump,
        timed(lambda: derived(pickle.loads(data)), reps)[:2])
    fast = eom.compile()
    *dump, data = timed(lambda: pickle.dumps(fast), reps)
    row("compiled object: load the cached library again", data, dump, timed(lambda: pickle.loads(data), reps)[:2])
    leaves = [value for value in vars(eom).values() if isinstance(value, ca.SX)]
    *dump, data = timed(lambda: one_serialize(leaves), reps)
    row(f"the {len(leaves)} derived terms and symbols, one SX.serialize", data, dump,
        timed(lambda: ca.SX.deserialize(data), reps)[:2])
    *dump, data = timed(lambda: string_serializer(leaves), reps)
    row(f"the {len(leaves)} derived terms and symbols, one StringSerializer", data, dump,
        timed(lambda: ca.StringDeserializer(data).unpack(), reps)[:2])


if __name__ == "__main__":
    main()
