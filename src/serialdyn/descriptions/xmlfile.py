"""Reading robot files as XML, defused: what every XML description (URDF, MJCF) needs from
a parser.

Parsed with the standard library's expat, names taken literally (no namespace processing:
a prefixed name is just a name nobody asks for). Entity declarations are refused: robot
files have no use for them, and they are how XML reads other files (XXE) or expands a few
bytes into gigabytes. expat never fetches an external DTD. Nesting is bounded, so that
walking the tree recursively cannot exhaust Python's stack.
"""

import os
import xml.etree.ElementTree as ET
from pathlib import Path
from xml.parsers import expat

from ..errors import SerialdynError, describe, reason

# Deeper than any robot file (a chain of n MJCF bodies nests about n + 3 elements), and far
# inside Python's stack for a reader that recurses once per level.
MAX_NESTING = 128
# Any description file, and an MJCF with its includes together: 80 times the largest published
# robot file at hand (example-robot-data's tiago_dual.urdf, 206 KiB), room for the 32,000-link
# rows of benchmarks/urdf_parse.py (a 1000-link DH file is 300 kB). Reading is linear; the
# slowest kind, an MJCF of nothing but sites, costs about 12 µs a byte (its frames): about
# three minutes at the limit.
MAX_FILE_BYTES = 16 * 2**20


def file_path(path, kind):
    """``path`` as a Path, when it is a str or os.PathLike naming a ``kind`` file."""
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise SerialdynError(f"path: {describe(path)} is not a path; expected a str or pathlib.Path naming {kind}")
    return Path(path)


def regular_file(path, kind):
    """``path`` if it is not something other than a regular file: a FIFO or a device would
    block or never end a read."""
    try:
        special = path.exists() and not path.is_file()
    except OSError as error:   # a name too long for the file system, say
        raise SerialdynError(f"path: {describe(str(path))} cannot be read ({error.strerror}); expected {kind} "
                             "that can be read") from None
    if special:
        raise SerialdynError(f"path: {str(path)!r} is not a regular file; expected {kind}")
    return path


def bounded_read(path, limit, kind):
    """The bytes of the regular file ``path`` (``kind``, for messages), or None if it holds
    more than ``limit``: the read stops there."""
    regular_file(path, kind)
    try:
        with open(path, "rb") as file:
            data = file.read(limit + 1)
    except (OSError, ValueError) as error:   # ValueError: a NUL in the path
        raise SerialdynError(f"path: {str(path)!r} cannot be read ({reason(error)}); expected {kind} that can be read") from None
    return data if len(data) <= limit else None


def read_xml(path, kind, budget=None):
    """The root element of the XML file ``path``, which should be ``kind`` (for messages), and
    its size; at most ``budget`` bytes (what its includer left of MAX_FILE_BYTES, else all)."""
    budget = MAX_FILE_BYTES if budget is None else budget
    data = bounded_read(path, budget, kind)
    if data is None:
        raise SerialdynError(f"{path.name}: larger than {budget} bytes (with the files that include it: at most "
                             f"{MAX_FILE_BYTES} together); expected {kind} of robot size")
    builder = ET.TreeBuilder()
    parser = expat.ParserCreate()
    depth = [0]

    def start(tag, attributes):
        depth[0] += 1
        if depth[0] > MAX_NESTING:
            raise SerialdynError(f"{path.name}: <{tag}> is nested {depth[0]} deep; expected at most {MAX_NESTING} levels")
        builder.start(tag, attributes)

    def end(tag):
        depth[0] -= 1
        builder.end(tag)

    def entity(name, *_):
        raise SerialdynError(f"{path.name}: declares the XML entity {name!r}; expected {kind} without entity declarations")

    parser.StartElementHandler, parser.EndElementHandler = start, end
    parser.EntityDeclHandler = entity
    try:
        parser.Parse(data, True)
    except SerialdynError:
        raise
    except (expat.ExpatError, LookupError, ValueError) as error:   # the last two: an unknown or multi-byte encoding
        raise SerialdynError(f"{path.name}: not valid XML ({error}); expected {kind}") from None
    return builder.close(), len(data)
