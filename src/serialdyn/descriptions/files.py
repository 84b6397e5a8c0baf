"""Chain files: TOML and JSON descriptions of planar and DH chains, URDF and MJCF.

Schema (TOML shown; JSON has the same keys)::

    name = "puma560"
    type = "dh"                 # "dh" or "planar"
    convention = "standard"     # dh only: "standard" or "modified"
    gravity = [0, 0, -9.81]     # dh: a vector in the world frame; planar: g along -Y
    base = [[1,0,0,0], [0,1,0,0], [0,0,1,0], [0,0,0,1]]   # dh only, optional

    [[links]]                   # dh: one table per joint, base to tip
    a = 0.0                     # numbers, names ("a2") or expressions ("-pi/2")
    alpha = "pi/2"
    d = 0.0
    theta = 0.0
    joint = "revolute"          # or "prismatic"; optional, revolute by default
    mass = 1.0
    com = [0, 0, 0]             # in link frame i of the convention
    inertia = [0.1, 0.1, 0.1, 0, 0, 0]   # [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] or 3 rows of 3
    viscous = 0.0               # optional joint friction and reflected rotor inertia
    coulomb = 0.0
    armature = 0.0

A planar file instead gives ``n`` and/or the lists ``lengths``, ``masses``, ``inertias``
and optionally ``com``, ``viscous``, ``coulomb``, ``armature`` (the arguments of sd.planar).
"""

import json
import os
from dataclasses import replace
from pathlib import Path

from ..errors import SerialdynError, describe
from .chain import Body
from .dh import dh_chain
from .planar import planar
from .symbols import MAGNITUDE
from . import xmlfile

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

_DH_TOP = {"name", "type", "convention", "gravity", "base", "links"}
_PLANAR_TOP = {"name", "type", "n", "lengths", "masses", "inertias", "com", "gravity",
               "viscous", "coulomb", "armature"}
_BODY_KEYS = ("mass", "com", "inertia")

def load(path, tip=None, snap=None, strict=False):
    """The Chain described by a .toml, .json, .urdf or MJCF .xml file (``tip``: URDF and MJCF;
    ``snap``: URDF only; ``strict``: refuse inertias that no rigid body has instead of warning)."""
    if not isinstance(path, (str, os.PathLike)):
        raise SerialdynError(f"path: {describe(path)} is not a path; expected a str or pathlib.Path")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".urdf":
        from .urdf import from_urdf

        return from_urdf(path, tip=tip, snap=snap, strict=strict)
    if suffix == ".xml":
        from .mjcf import from_mjcf

        if snap is not None:
            raise SerialdynError(f"snap: {snap!r} given for {path.name}; expected it only with a .urdf (MJCF has no snap)")
        return from_mjcf(path, tip=tip, strict=strict)
    if suffix not in (".toml", ".json"):
        raise SerialdynError(f"path: {str(path)!r} has suffix {suffix!r}; expected .toml, .json, .urdf or .xml (MJCF)")
    for option, value in (("tip", tip), ("snap", snap)):
        if value is not None:
            raise SerialdynError(f"{option}: {value!r} given for {path.name}; expected it only with a .urdf"
                                 + (" or an MJCF .xml" if option == "tip" else ""))
    data = _parsed(_text(path), path.name, suffix)
    return from_dict(data, source=str(path), default_name=path.stem, strict=strict)


def _text(path):
    """The file's text: UTF-8 (after a byte-order mark, which Windows editors write), at
    most xmlfile.MAX_FILE_BYTES."""
    raw = xmlfile.bounded_read(path, xmlfile.MAX_FILE_BYTES, "a chain file")
    if raw is None:
        raise SerialdynError(f"{path.name}: larger than {xmlfile.MAX_FILE_BYTES} bytes; expected a chain file")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise SerialdynError(
            f"{path.name}: byte {raw[error.start]:#04x} at offset {error.start} is not UTF-8; expected a UTF-8 text file"
        ) from None


def _parsed(text, name, suffix):
    """TOML or JSON as Python data; nesting past Python's recursion limit and integers past its
    4300 digits for text are refused, as invalid files are."""
    kind = suffix[1:].upper()
    try:
        if suffix == ".toml":
            return tomllib.loads(text)
        return json.loads(text, object_pairs_hook=lambda pairs: _unique_keys(pairs, name))
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as error:
        raise SerialdynError(f"{name}: not valid {kind} ({error})") from None
    except SerialdynError:  # a duplicate key; a ValueError too, but not the one below
        raise
    except RecursionError:
        raise SerialdynError(f"{name}: nested too deeply to read; expected a chain file") from None
    except ValueError:  # an integer too long for int(): tomllib and json report no position
        raise SerialdynError(
            f"{name}: holds an integer of more than 4300 digits; expected numbers within ±{MAGNITUDE:g}"
        ) from None


def _unique_keys(pairs, name):
    """A JSON object as a dict, refusing a key given twice, which json would resolve silently
    (the last wins) and TOML refuses."""
    out = {}
    for key, value in pairs:
        if key in out:
            raise SerialdynError(f"{name}: key {key!r} appears twice in one object; expected each key once")
        out[key] = value
    return out


def from_dict(data, source="", default_name="chain", strict=False):
    """A Chain from the schema above, already parsed into a dict."""
    if not isinstance(data, dict):
        raise SerialdynError(f"file: top level is {describe(data)}; expected a table of keys")
    kind = data.get("type")
    name = data.get("name", default_name)
    if kind == "planar":
        _only(data, _PLANAR_TOP, "file")
        args = {k: v for k, v in data.items() if k not in ("name", "type")}
        chain = planar(name=name, strict=strict, **args)
    elif kind == "dh":
        _only(data, _DH_TOP, "file")
        links = data.get("links")
        if not isinstance(links, list) or not links:
            raise SerialdynError(f"links: {describe(links)}; expected a non-empty list of [[links]] tables")
        rows, bodies = [], []
        for k, link in enumerate(links):
            if not isinstance(link, dict):
                raise SerialdynError(f"links[{k}]: {describe(link)} is not a table; expected DH keys and mass, com, inertia")
            if "mass" not in link:
                raise SerialdynError(f"links[{k}].mass: missing; expected the link's mass")
            rows.append({key: v for key, v in link.items() if key not in _BODY_KEYS})
            bodies.append(Body(**{key: link[key] for key in _BODY_KEYS if key in link}))
        chain = dh_chain(rows, data.get("convention", "standard"), bodies, data.get("gravity", (0, 0, -9.81)),
                         data.get("base"), name, strict, rows_field="links", bodies_field="links")
    else:
        raise SerialdynError(f"type: {describe(kind)} is not a chain type; expected 'dh' or 'planar'")
    return _with_source(chain, source)


def _only(data, allowed, field):
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise SerialdynError(f"{field}: unknown keys {unknown}; expected only {sorted(allowed)}")


def _with_source(chain, source):
    return replace(chain, source=source) if source else chain
