"""The command line: ``serialdyn derive`` and ``serialdyn show``."""

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path

from .errors import SerialdynError
from .mechanics.terms import TERMS

SHOWN = ("I", "h", "gamma", "gravity", "friction", "tau", "T", "V")


def main(argv=None):
    parser = argparse.ArgumentParser(prog="serialdyn", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    derive = commands.add_parser("derive", help="derive the equations of motion and write NAME.h, NAME.c")
    derive.add_argument("description", help="a .toml / .json chain file or a .urdf")
    derive.add_argument("--out", required=True, help="directory for the C files")
    derive.add_argument("--name", help="prefix of the C files and symbols (default: the file's stem)")
    derive.add_argument("--tip", help="URDF: the link the chain ends at")
    derive.add_argument("--snap", type=float, help="URDF: round angles within TOL of a right angle (changes the model slightly)")
    derive.add_argument("--frame", action="append", default=[], metavar="FRAME",
                        help="also NAME_pose_FRAME, NAME_jacobian_FRAME, NAME_jacobian_dot_dtheta_FRAME (repeatable)")
    show = commands.add_parser("show", help="print the derived terms")
    show.add_argument("description", help="a .toml / .json chain file or a .urdf")
    show.add_argument("term", nargs="?", help=f"one term or entry, e.g. tau, I[1,2], h2 (terms: {', '.join(TERMS)})")
    show.add_argument("--tip", help="URDF: the link the chain ends at")
    show.add_argument("--snap", type=float, help="URDF: round angles within TOL of a right angle (changes the model slightly)")
    show.add_argument("--latex", action="store_true", help="print LaTeX in textbook notation")
    show.add_argument("--raw", action="store_true", help="print CasADi's expression graphs, unsimplified (fast)")
    args = parser.parse_args(argv)
    try:
        return _derive(args) if args.command == "derive" else _show(args)
    except SerialdynError as error:
        print(f"serialdyn: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader (head, less) has closed the pipe: stop quietly, as Unix tools do.
        sys.stderr.close()
        return 0


def _equations(args):
    from . import derive, load

    return derive(load(args.description, tip=args.tip, snap=args.snap))


def _derive(args):
    from .c.codegen import generate_c

    eom = _equations(args)
    name = args.name or Path(args.description).stem
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # Written beside the target, then moved: a failure leaves nothing half-written.
    staging = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=out))
    try:
        paths = generate_c(eom, staging, name, frames=args.frame)
        for path in paths:
            os.replace(path, out / Path(path).name)
            print(out / Path(path).name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return 0


def _show(args):
    """Each entry on a line, in the textbook notation that sd.check reads back (c23, dtheta1)."""
    from .notation.entries import entry, entry_names
    from .notation.printing import plain

    eom = _equations(args)
    terms = [args.term] if args.term else list(SHOWN)
    for term in terms:
        if args.latex:
            print(f"{term} = {eom.latex(term)}")
            continue
        for name in entry_names(eom, term):
            text = " ".join(str(entry(eom, name)).split()) if args.raw else plain(eom, name)
            print(f"{name} = {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
