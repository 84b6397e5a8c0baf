"""The command line: ``serialdyn derive`` and ``serialdyn show``.

As Unix tools do: options stand anywhere among the arguments; bad input is one line on stderr,
``serialdyn: error: ...``, and status 2; a closed pipe ends the output quietly; ``derive``
writes all of its files or none of them, also when SIGINT or SIGTERM stops it.
"""

import argparse
import itertools
import os
import shutil
import signal
import sys
import tempfile
import warnings
from contextlib import contextmanager, suppress
from pathlib import Path

from . import __version__
from .errors import SerialdynError, describe
from .notation.entries import TERMS as SHOWABLE

SHOWN = ("I", "h", "gamma", "gravity", "friction", "tau", "T", "V")
# notation.customized.FORMS, not imported here: it brings SymPy along
FORMS = ("auto", "expanded", "customized")
SIGNALS = (signal.SIGINT, signal.SIGTERM)
SUMMARY = "Derive the equations of motion of a serial robot arm; print them or write them as C."
EXAMPLES = """examples:
  serialdyn show examples/planar3r.toml              every entry of I, h, gamma, gravity, friction, tau, T, V
  serialdyn show examples/planar3r.toml "I[1,2]"     one entry (--latex: as LaTeX)
  serialdyn show examples/puma560_standard.toml tau --form customized   short named assignments
  serialdyn derive robot.urdf --tip hand --out build --name robot      build/robot.h, build/robot.c

Run 'serialdyn COMMAND --help' for a command's options."""


class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived: unwind (so that staged files are removed), then die of it."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def main(argv=None):
    args = parse(sys.argv[1:] if argv is None else list(argv))
    try:
        with _signals, warnings.catch_warnings():
            warnings.showwarning = _warning_line
            status = _derive(args) if args.command == "derive" else _show(args)
            _signals.check()
            return status
    except SerialdynError as error:
        print(f"serialdyn: error: {' '.join(str(error).splitlines())}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader (head, less) has closed the pipe: stop quietly, as Unix tools do.
        sys.stderr.close()
        return 0
    except Interrupted as interrupted:
        # Die of the signal, so that the shell or the parent process sees what stopped us.
        signal.signal(interrupted.signum, signal.SIG_DFL)
        signal.raise_signal(interrupted.signum)
    except Exception as error:  # a bug in serialdyn, still reported as a line, not a traceback
        print(f"serialdyn: internal error: {type(error).__name__}: {' '.join(str(error).splitlines())} "
              "(please report it)", file=sys.stderr)
        return 1


def _warning_line(message, category, filename, lineno, file=None, line=None):
    """A warning (e.g. sd.PhysicalConsistencyWarning) as one line, like the errors."""
    print(f"serialdyn: warning: {' '.join(str(message).splitlines())}", file=sys.stderr)


def parse(argv):
    """The arguments, with options before, between or after the positional ones."""
    parser, commands = parsers()
    if argv[:1] and argv[0] in commands:
        args = commands[argv[0]].parse_intermixed_args(argv[1:])
        args.command = argv[0]
        return args
    return parser.parse_args(argv)   # --help, --version or a usage error: each exits


def parsers():
    """The top-level parser (its help lists the commands) and each command's own parser."""
    parser = argparse.ArgumentParser(prog="serialdyn", description=SUMMARY, epilog=EXAMPLES,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"serialdyn {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    derive = commands.add_parser("derive", help="write the C code: OUT/NAME.h and OUT/NAME.c",
                                 description="Derive the equations of motion and write OUT/NAME.h and "
                                             "OUT/NAME.c (both or neither).")
    _description_arguments(derive)
    derive.add_argument("--out", required=True, help="directory for the C files (made if missing)")
    derive.add_argument("--name", help="prefix of the C files and symbols, a C identifier (default: the file's stem)")
    derive.add_argument("--frame", action="append", default=[], metavar="FRAME",
                        help="also NAME_pose_FRAME, NAME_jacobian_FRAME, NAME_jacobian_dot_dtheta_FRAME (repeatable)")
    show = commands.add_parser("show", help="print the equations of motion in textbook notation",
                               description="Print the derived terms, one entry a line, as text sd.check reads back.")
    _description_arguments(show)
    show.add_argument("term", nargs="?", metavar="TERM",
                      help=f"one term or entry, e.g. tau, I[1,2], h2 (terms: {', '.join(SHOWABLE)})")
    show.add_argument("--latex", action="store_true", help="print LaTeX in textbook notation")
    show.add_argument("--raw", action="store_true", help="print CasADi's expression graphs, unsimplified (fast)")
    show.add_argument("--form", choices=FORMS, default="auto",
                      help="expanded: each entry as one sum; customized: short assignments of named "
                           "intermediates ending in the entries, with their operation count (fast); "
                           "auto (default): expanded where every entry is at most ~2,000 characters, "
                           "else customized")
    return parser, {"derive": derive, "show": show}


def _description_arguments(parser):
    parser.add_argument("description", metavar="DESCRIPTION", help="a .toml / .json chain file, a .urdf or an MJCF .xml")
    parser.add_argument("--tip", help="URDF, MJCF: the link (body) the chain ends at")
    parser.add_argument("--snap", type=float, metavar="TOL",
                        help="URDF: round angles within TOL of a right angle (changes the model slightly)")
    parser.add_argument("--strict", action="store_true",
                        help="refuse inertias no rigid body has (triangle inequality) instead of warning")


def _equations(args):
    from . import derive, load

    return derive(load(args.description, tip=args.tip, snap=args.snap, strict=args.strict))


def _derive(args):
    """OUT/NAME.h and OUT/NAME.c, generated in a staging directory inside OUT and then moved
    into place together; the name and OUT are checked before anything is derived or written."""
    from .c.codegen import c_name, generate_c

    default = args.name is None
    name = c_name(Path(args.description).stem if default else args.name,
                  "--name (default: the file's stem)" if default else "--name")
    out = Path(args.out)
    targets = _targets(out, name)
    eom = _equations(args)
    made, staging, published = [], None, False
    try:
        with _signals.held():
            made = _make_directory(out)
            staging = Path(tempfile.mkdtemp(prefix=".serialdyn-", dir=out))
        staged = [Path(p) for p in generate_c(eom, staging, name, frames=args.frame)]
        _signals.check()
        with _signals.held():
            _publish(staged, out)
            published = True
    except OSError as error:
        raise SerialdynError(f"--out: {str(out)!r} cannot take the files ({error.strerror or error}); "
                             "expected a writable directory") from None
    finally:
        with _signals.held():
            if staging is not None:
                shutil.rmtree(staging, ignore_errors=True)
            for directory in [] if published else made:
                with suppress(OSError):
                    directory.rmdir()
    for target in targets:
        print(target)
    return 0


def _targets(out, name):
    """OUT/NAME.h and OUT/NAME.c, if they can be written: OUT a writable directory or a path
    one can be made at, the names short enough, and neither a directory already."""
    try:
        existing = next(p for p in (out, *out.parents) if p.exists())
    except OSError as error:   # a name too long for the file system, say
        raise SerialdynError(f"--out: {describe(str(out))} cannot be a directory ({error.strerror}); expected a "
                             "directory (or a path where one can be made)") from None
    if not existing.is_dir():
        raise SerialdynError(f"--out: {str(existing)!r} is not a directory; expected a directory "
                             "(or a path where one can be made)")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise SerialdynError(f"--out: {str(existing)!r} is not writable; expected a directory you may write into")
    longest = os.pathconf(existing, "PC_NAME_MAX")
    targets = [out / f"{name}{suffix}" for suffix in (".h", ".c")]
    for target in targets:
        if len(os.fsencode(target.name)) > longest:
            raise SerialdynError(f"--name: {name[:20]!r}... has {len(name)} characters; expected at most "
                                 f"{longest - 2}, so that {target.suffix} files can be named after it")
        _replaceable(target)
    return targets


def _replaceable(target):
    """Whether ``target`` exists; a SerialdynError if it is something other than a file."""
    if os.path.lexists(target) and not target.is_file():
        raise SerialdynError(f"--out: {str(target)!r} exists and is not a file; expected a file "
                             "serialdyn may replace, or nothing")
    return os.path.lexists(target)


def _make_directory(out):
    """Make OUT and its missing parents; return those made, deepest first."""
    missing = list(itertools.takewhile(lambda p: not p.exists(), (out, *out.parents)))
    out.mkdir(parents=True, exist_ok=True)
    return missing


def _publish(staged, out):
    """Move the staged files into OUT, all or none: each replaces its target in one step, and
    a file they replace is kept in the staging directory until every move is done, to go
    back if one fails."""
    moved = []      # (target, the file it replaced, or None)
    try:
        for path in staged:
            target = out / path.name
            replaced = path.with_name(f"{path.name}.replaced") if _replaceable(target) else None
            if replaced:
                _keep(target, replaced)
            moved.append((target, replaced))
            os.replace(path, target)
    except BaseException:
        for target, replaced in reversed(moved):
            if replaced is None:
                target.unlink(missing_ok=True)
            else:
                os.replace(replaced, target)
        raise


def _keep(target, aside):
    """``aside``: a second name for ``target``'s file (a hard link, so that ``target`` stays in
    place), or a copy where the filesystem has no hard links."""
    try:
        os.link(target, aside, follow_symlinks=False)
    except OSError:
        shutil.copy2(target, aside, follow_symlinks=False)


class Signals:
    """While entered, SIGINT and SIGTERM raise Interrupted, so that ``finally`` clauses run;
    inside ``held()`` they wait until the block is done (a publication or a clean-up is
    never cut in half). CasADi swallows an exception raised while its argument checks call
    back into Python: ``check()`` raises it again."""

    def __init__(self):
        self.received, self.holding, self.previous = None, False, {}

    def __enter__(self):
        self.received = None
        self.previous = {s: signal.signal(s, self._arrived) for s in SIGNALS}
        return self

    def __exit__(self, *exception):
        for s, handler in self.previous.items():
            signal.signal(s, handler)

    def _arrived(self, signum, frame):
        self.received = signum
        if not self.holding:
            raise Interrupted(signum)

    @contextmanager
    def held(self):
        self.holding = True
        try:
            yield
        finally:
            self.holding = False
        self.check()

    def check(self):
        if self.received is not None:
            raise Interrupted(self.received)


_signals = Signals()


def _show(args):
    """Each entry on a line, in the textbook notation that sd.check reads back (c23, dtheta1)."""
    from .notation.customized import readable
    from .notation.entries import entry, entry_names
    from .notation.printing import plain
    from .progress import steps

    eom = _equations(args)
    terms = [args.term] if args.term else list(SHOWN)
    for term in steps(terms, "printing"):
        if args.form == "customized" and not args.raw:
            form = eom.customized(term)
            print(form.latex if args.latex else form)
            continue
        if args.latex:
            text = eom.latex(term, form=args.form)
            # a customized form comes as its note (a % comment) and an align block
            print(text if text.startswith("%") else f"{term} = {text}")
            continue
        names = entry_names(eom, term)
        if args.raw:
            texts = [" ".join(str(entry(eom, name)).split()) for name in names]
        elif args.form == "auto":
            texts, note = readable(eom, term, lambda name: plain(eom, name))
            if note is not None:
                print(f"# {note}\n{eom.customized(term)}")
                continue
        else:
            texts = [plain(eom, name) for name in names]
        for name, text in zip(names, texts):
            print(f"{name} = {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
