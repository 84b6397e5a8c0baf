"""The per-user cache of compiled libraries: the compiler, the key, atomic publication.

An entry is a directory named by the SHA-256 of what decides the library's bytes (the code,
the compiler, its flags). A build happens in a private directory that is then renamed into
place in one step (os.replace), so processes building the same library at once never see
half of it; an entry is used only after its sidecar ``meta.json`` confirms the key and the
SHA-256 of the library's bytes, and rebuilt otherwise.
"""

import functools
import hashlib
import json
import os
import platform
import shlex
import shutil
import subprocess
import tempfile
import uuid
import warnings
from pathlib import Path

from ..errors import SerialdynError, describe, reason
from ..progress import running

LIBRARY = "library.so"
LAYOUT = "serialdyn-cache-1"    # changes when what an entry holds changes
DEFAULT_FLAGS = ("-O2",)
_WARNED = set()


class CompileError(SerialdynError):
    """The C compiler failed on the generated code: a compiler or flags that do not work."""


def compiler_command(compiler=None):
    """The compiler as an argument list: ``compiler``, else $CC, else cc, gcc or clang; None if absent."""
    if compiler is not None:
        words = _words(compiler, "compiler") if isinstance(compiler, str) else None
        if not words or shutil.which(words[0]) is None:
            raise SerialdynError(f"compiler: {describe(compiler)} is not a command found on PATH; "
                                 "expected e.g. 'cc', 'gcc' or a path to a C compiler")
        return [shutil.which(words[0])] + words[1:]
    if os.environ.get("CC"):
        words = _words(os.environ["CC"], "$CC")
        return [shutil.which(words[0])] + words[1:] if words and shutil.which(words[0]) else None
    found = next((shutil.which(c) for c in ("cc", "gcc", "clang") if shutil.which(c)), None)
    return [found] if found else None


def _words(command, field):
    """A command line split as a shell would."""
    try:
        return shlex.split(command)
    except ValueError as error:
        raise SerialdynError(f"{field}: {describe(command)} is not a command line ({error}); expected a "
                             "command such as 'gcc' or 'clang -m64'") from None


def flag_list(flags):
    if isinstance(flags, str) or not all(isinstance(f, str) for f in flags):
        raise SerialdynError(f"flags: {describe(flags)}; expected a list of strings such as ['-O2']")
    return list(flags)


def cache_directory(cache=None):
    """``cache``, else $SERIALDYN_CACHE, else $XDG_CACHE_HOME/serialdyn or ~/.cache/serialdyn,
    created if missing. It may be read-only: its valid entries are then used, and only a
    build is refused (see ``build``)."""
    if cache is not None and not (isinstance(cache, (str, os.PathLike)) and str(cache)):
        raise SerialdynError(f"cache: {describe(cache)} is not a directory; expected a non-empty path as a str "
                             "or pathlib.Path ('.' for the current directory), or None for the default")
    default = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "serialdyn"
    directory = Path(cache if cache is not None else os.environ.get("SERIALDYN_CACHE") or default)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as error:   # ValueError: a NUL in the path
        raise SerialdynError(f"cache: {str(directory)!r} cannot be created ({reason(error)}); expected a "
                             "writable directory (the cache= argument or $SERIALDYN_CACHE)") from None
    return directory


def cache_key(command, flags, sources, identity=()):
    """SHA-256 of what decides the library's bytes: the compiler (its file's identity, not a
    subprocess), the flags, the host CPU under -march=native, and the sources without their
    opening comment (which carries the generation date)."""
    digest = hashlib.sha256(LAYOUT.encode())
    executable = os.stat(os.path.realpath(command[0]))
    parts = [os.path.realpath(command[0]), str(executable.st_size), str(executable.st_mtime_ns), *command[1:],
             "\0", *flags, "\0", platform.machine(), *identity]
    if "-march=native" in flags:
        parts.append(host_cpu())
    for name, text in sorted(sources.items()):
        body = text.split(" */\n", 1)[1] if text.startswith("/*\n") else text
        parts += ["\0", name, "\0", body]
    for part in parts:
        digest.update(part.encode() + b"\0")
    return digest.hexdigest()


@functools.cache
def host_cpu():
    """The CPU's model and instruction-set flags, which -march=native code depends on (read
    once a process: a compile asks for them twice, for the cache key and the pickle)."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return platform.processor()
    return "\n".join(sorted({x for x in lines if x.startswith(("model name", "flags"))}))


def accepts(command, flag):
    """Whether the compiler takes ``flag`` (e.g. -march=native, which some compilers and
    architectures refuse), on a translation unit of one declaration."""
    with tempfile.TemporaryDirectory() as work:
        (Path(work) / "probe.c").write_text("typedef int serialdyn_probe;\n")
        step = [*command, flag, "-c", "probe.c", "-o", "probe.o"]
        return subprocess.run(step, cwd=work, capture_output=True).returncode == 0


def cached_library(directory, command, flags, sources, libraries=(), identity=()):
    """The path of the valid library built from ``sources``, compiling only if none is cached;
    ``identity``: what else the library's bytes depend on."""
    key = cache_key(command, flags + list(libraries), sources, identity)
    entry = directory / key
    if not valid_entry(entry, key):
        build(directory, key, command, flags, sources, libraries)
    return entry / LIBRARY


def valid_entry(entry, key):
    """Whether ``entry`` holds a library whose sidecar names ``key`` and the library's SHA-256."""
    try:
        meta = json.loads((entry / "meta.json").read_text())
        return meta["key"] == key and meta["sha256"] == hashlib.sha256((entry / LIBRARY).read_bytes()).hexdigest()
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _compile_then_link(command, flags, sources, libraries):
    """The commands that build LIBRARY: each source compiled with ``flags``, then linked with
    -shared (and -flto flags) only. Linked with -ffast-math, -Ofast or
    -funsafe-math-optimizations, GCC before 13 adds crtfastmath.o even to a shared library,
    whose constructor sets flush-to-zero for the whole process that loads it: Python and
    numpy would then lose their subnormal numbers."""
    objects = [f"{Path(name).stem}.o" for name in sources]
    compile_flags = [f for f in flags if f != "-shared"]
    link_flags = ["-shared"] + [f for f in flags if f.startswith("-flto")]
    return ([[*command, *compile_flags, "-c", name, "-o", obj] for name, obj in zip(sources, objects)]
            + [[*command, *link_flags, "-o", LIBRARY, *objects, *libraries]])


def build(directory, key, command, flags, sources, libraries):
    """Compile in a private directory, then rename it to ``key`` in one step."""
    if not os.access(directory, os.W_OK | os.X_OK):
        raise SerialdynError(f"cache: {str(directory)!r} is not writable and holds no library for this "
                             "code, compiler and flags; expected a writable directory (the cache= argument "
                             "or $SERIALDYN_CACHE)")
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=directory))
    try:
        for name, text in sources.items():
            (work / name).write_text(text)
        # Relative names: the library's bytes then do not depend on the private directory's name.
        arguments = _compile_then_link(command, flags, [n for n in sources if n.endswith(".c")], libraries)
        with running(f"compiling {' '.join(n for n in sources if n.endswith('.c'))}"):
            for step in arguments:
                result = subprocess.run(step, capture_output=True, text=True, cwd=work)
                if result.returncode != 0:
                    raise CompileError(f"compiler: {shlex.join(step)} failed on the generated code:\n"
                                       f"{result.stderr[-4000:]}\nexpected a C compiler and flags it accepts")
        if not (work / LIBRARY).is_file():
            raise CompileError(f"compiler: {shlex.join(arguments[-1])} succeeded but wrote no {LIBRARY}; expected "
                               "a C compiler (the compiler= argument or $CC)")
        digest = hashlib.sha256((work / LIBRARY).read_bytes()).hexdigest()
        (work / "meta.json").write_text(json.dumps({"key": key, "sha256": digest, "command": arguments}, indent=1))
        publish(work, directory / key, key)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def publish(work, entry, key):
    """Rename ``work`` to ``entry``; an entry already there is kept if valid (another process
    built it first) or moved aside and deleted if not."""
    for _ in range(5):
        try:
            os.replace(work, entry)
            return
        except OSError:
            if valid_entry(entry, key):
                return
        aside = entry.with_name(f".stale-{uuid.uuid4().hex}")
        try:
            os.replace(entry, aside)
        except FileNotFoundError:
            continue
        if aside.is_dir():
            shutil.rmtree(aside, ignore_errors=True)
        else:
            aside.unlink()
    raise CompileError(f"cache: could not put a library at {str(entry)!r}")


def warn_once(message, stacklevel):
    """warnings.warn, once per process; stacklevel points at the user's eom.compile()."""
    if message not in _WARNED:
        _WARNED.add(message)
        warnings.warn(message, RuntimeWarning, stacklevel=stacklevel)


