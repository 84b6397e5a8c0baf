"""Nothing from a description reaches the generated C except as inert comment text.

Joint names (from a URDF and from DH rows), link names, chain names and the source path
carry comment terminators, line breaks, # directives, trigraphs, backslash-newlines, control
characters and non-ASCII; the C still compiles with -Werror, and once its comments are
removed none of that text is left but joint names rewritten into identifiers (c_<joint>). A URDF joint name that once put a constructor into the
library that eom.compile() loads no longer runs anything. Parameter names cannot be hostile
(they are identifiers, or the description refuses them); NAME follows codegen.c_name.
"""

import dataclasses
import os
import re
import subprocess
from pathlib import Path
from xml.sax.saxutils import quoteattr

import casadi as ca
import numpy as np
import pytest
from cbuild import CC, STRICT, symbols

import serialdyn as sd
from serialdyn.c.codegen import NAME_LENGTH

HOSTILE = [
    "j */ int EVIL_TERMINATOR(void) { return 1; } /*",
    "line\n#include <EVIL_INCLUDE.h>\n",
    "tri ??/\n*/ int EVIL_TRIGRAPH; /*",
    "back\\\n*/ int EVIL_SPLICE; /*",
    "#define EVIL_DEFINE 1",
    "\u00fcn\u00efc\u00f8d\u00e9 \u540d\u524d \u2028 EVIL_UNICODE */ /*",
    "tab\tcr\r EVIL_CONTROL \x7f ??= ??' ??! %: <: */",
]
BINARY = "nul\x00 esc\x1b bs\x08 EVIL_BINARY */"   # not even a character reference in XML: DH only


def constructor(marker):
    """The attack of issue 18: a function run when the library is loaded."""
    return (f'j */ __attribute__((constructor)) static void EVIL_CONSTRUCTOR(void) {{ extern int system(const char *); '
            f'system("touch {marker}"); }} /*')


def urdf(robot, joints, links):
    """A chain of revolute joints, each link with a mass."""
    text = [f"<robot name={quoteattr(robot)}>", f"<link name={quoteattr(links[0])}/>"]
    for k, (joint, link) in enumerate(zip(joints, links[1:])):
        text += [f'<link name={quoteattr(link)}><inertial><mass value="{1 + k}"/><origin xyz="0.1 0 0"/>'
                 '<inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial></link>',
                 f'<joint name={quoteattr(joint)} type="revolute"><parent link={quoteattr(links[k])}/>'
                 f'<child link={quoteattr(link)}/><origin xyz="0.3 0 0.1"/><axis xyz="0 {k % 2} {1 - k % 2}"/>'
                 '<limit effort="1" velocity="1" lower="-1" upper="1"/></joint>']
    return "\n".join(text + ["</robot>"])


def without_comments(path):
    """The C as the compiler's tokens see it: comments removed, nothing expanded or included."""
    result = subprocess.run([CC, "-fpreprocessed", "-dD", "-E", "-P", "-trigraphs", str(path)],
                            capture_output=True, text=True, check=True)
    return result.stdout


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    """Three chains whose every name is hostile, generated into one directory: (directory,
    {NAME: the chain}, the paths of the sources)."""
    directory = tmp_path_factory.mktemp("hostile")
    folder = directory / "dir *" / " ??" / "\n#include <EVIL_PATH.h> \u00e9"   # the path holds */ ??/
    folder.mkdir(parents=True)
    path = folder / "robot.urdf"
    links = [f"{h} link{k}" for k, h in enumerate([HOSTILE[-1]] + HOSTILE)]
    path.write_text(urdf(HOSTILE[0], HOSTILE, links))
    rows = [dict(a=0.3, alpha=1.0, d=0.1, theta=0.0, name=h) for h in HOSTILE + [BINARY]]
    bodies = [sd.Body(mass=1.0 + k, com=[0.1, 0, 0], inertia=[0.1, 0.2, 0.3, 0, 0, 0]) for k in range(len(rows))]
    chains = {"from_urdf": sd.from_urdf(path),
              "from_dh": sd.dh(rows, bodies=bodies, name=HOSTILE[2]),
              "from_planar": sd.planar(2, name="x */ y ??/\n#define EVIL_PLANAR")}
    paths = []
    for name, chain in chains.items():
        paths += sd.generate_c(sd.derive(chain), directory, name)
    return directory, chains, paths


def test_every_hostile_name_field_reached_the_comments(hostile):
    """The test means something: the names are in the chains, and (made inert) in the C."""
    _, chains, paths = hostile
    assert [j.name for j in chains["from_urdf"].joints] == HOSTILE and chains["from_urdf"].name == HOSTILE[0]
    assert "\n" in chains["from_urdf"].source and [j.name for j in chains["from_dh"].joints] == HOSTILE + [BINARY]
    for path in paths:
        text = open(path).read()
        assert "EVIL" in text and text.isascii()


def test_the_c_compiles_strictly_and_nothing_hostile_is_left_outside_comments(hostile, tmp_path):
    directory, _, paths = hostile
    sources = [p for p in paths if p.endswith(".c")]
    result = subprocess.run([CC, *STRICT, "-trigraphs", "-Wcomment", "-O0", "-fPIC", "-shared", f"-I{directory}",
                             "-o", str(tmp_path / "hostile.so"), *sources, "-lm"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    for path in paths:
        code = without_comments(path)
        # joint names live on only as the identifiers of their sines and cosines
        tokens = set(re.findall(r"\w*EVIL\w*", code))
        assert code.isascii() and all(re.fullmatch(r"[cs]_\w+", x) for x in tokens), (path, tokens)
        assert all(re.fullmatch(r"#(define|ifn?def|if|elif|else|endif|error|include) ?.*", line)
                   for line in code.splitlines() if line.lstrip().startswith("#")), path
        assert not re.search(r"#include (?!<math\.h>|<stdint\.h>|<float\.h>|\"from_\w+\.h\")", code), path
    assert not [s for _, s in symbols(tmp_path / "hostile.so") if "EVIL" in s]


def test_hostile_frame_names_are_named_in_comments_only(hostile, tmp_path):
    """Frames keep their own names in the comments (escaped), for names that C identifiers
    cannot spell, and the code compiles strictly with nothing of them outside comments but
    the identifiers."""
    _, chains, _ = hostile
    eom = sd.derive(chains["from_urdf"])
    frames = [f for f in eom.frames if "EVIL" in f]
    header, source = sd.generate_c(eom, tmp_path, "arm", functions=["gravity"], frames=frames)
    text = open(header).read()
    assert len(frames) >= 5 and text.isascii() and "in the chain)" in text
    assert "<U+00FC>n<U+00EF>c<U+00F8>d<U+00E9>" in text      # the unicode name, spelled out
    result = subprocess.run([CC, *STRICT, "-trigraphs", "-Wcomment", "-O0", "-fPIC", "-shared",
                             "-o", str(tmp_path / "arm.so"), source, "-lm"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    code = without_comments(source)
    assert not re.search(r"#include (?!<math\.h>|<stdint\.h>|<float\.h>|\"arm\.h\")", code)
    assert all(re.fullmatch(r"[cs]_\w+|arm_\w+", x) for x in re.findall(r"\w*EVIL\w*", code))


def test_a_constructor_in_a_joint_name_does_not_run(tmp_path):
    marker = tmp_path / "constructor-ran"
    path = tmp_path / "robot.urdf"
    path.write_text(urdf("r", [constructor(marker), "j2"], ["base", "l1", "l2"]))
    fast = sd.derive(sd.from_urdf(path)).compile(cache=tmp_path / "cache", flags=["-O0"])
    assert fast.backend == "c" and np.all(np.isfinite(fast.gravity([0.1, 0.2])))
    assert not marker.exists()


@pytest.mark.parametrize("text", HOSTILE)
def test_hostile_parameter_names_are_refused(text):
    """As the name of a CasADi symbol refused; as a string read as a formula, refused or
    reduced to identifiers (Python's parser reads "line\n#include ..." as ``line``)."""
    with pytest.raises(sd.SerialdynError, match=r"^lengths\[0\]: "):
        sd.planar(lengths=[ca.SX.sym(text)], masses=[1.0], inertias=[0.1])
    try:
        chain = sd.planar(lengths=[text], masses=[1.0], inertias=[0.1])
    except sd.SerialdynError as error:
        assert str(error).startswith("lengths[0]: ")
    else:
        assert all(re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", p) for p in chain.param_names), chain.param_names


@pytest.mark.parametrize("name", ["a_", "_foo", "a__b", "9lives", "my-robot", "x" * (NAME_LENGTH + 1), "x" * 300,
                                  "math", "stdint", "Math", "STDIO", "panda\n", "r\u00f6bot", "", 12, None])
def test_names_that_cannot_be_the_c_name_are_refused(tmp_path, name):
    eom = sd.derive(sd.planar(lengths=[1.0], masses=[1.0], inertias=[0.1]))
    with pytest.raises(sd.SerialdynError, match="^name: "):
        sd.generate_c(eom, tmp_path, name)
    assert not list(tmp_path.iterdir())


def test_a_link_in_the_way_is_replaced_not_written_through(tmp_path):
    mine = tmp_path / "mine.txt"
    mine.write_text("the user's own file\n")
    (tmp_path / "arm.h").symlink_to(mine)
    header, source = sd.generate_c(sd.derive(sd.planar(2)), tmp_path, "arm", functions=["gravity"])
    assert mine.read_text() == "the user's own file\n"
    assert not Path(header).is_symlink() and "arm_gravity" in Path(header).read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.c", "arm.h", "mine.txt"]   # no temporary left
    assert oct(Path(source).stat().st_mode & 0o777) == oct(0o666 & ~current_umask())


def current_umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_a_directory_that_cannot_take_the_files_is_an_error_naming_it(tmp_path):
    eom = sd.derive(sd.planar(lengths=[1.0], masses=[1.0], inertias=[0.1]))
    a_file = tmp_path / "a_file"
    a_file.write_text("kept")
    for directory, why in ((3, "is not a path"), (b"out", "is not a path"), (None, "is not a path"),
                           (a_file, r"cannot take the files \(File exists\)"),
                           (tmp_path / ("d" * 5000), r"cannot take the files \(File name too long\)"),
                           (f"{tmp_path}/a\0b", r"cannot take the files \(embedded null byte\)")):
        with pytest.raises(sd.SerialdynError, match=f"^directory: .*{why}"):
            sd.generate_c(eom, directory, "arm")
    assert a_file.read_text() == "kept"


def test_every_name_the_rule_accepts_generates_valid_code(tmp_path):
    """Names that CasADi's function names refuse (a digit after _, one letter, the longest)."""
    eom = sd.derive(sd.planar(lengths=[1.0, 0.5], masses=[1.0, 1.0], inertias=[0.1, 0.1]))
    names = ["a", "a_1", "R2_d2", "x" * NAME_LENGTH, "int", "sd"]
    sources = [sd.generate_c(eom, tmp_path, name)[1] for name in names]
    result = subprocess.run([CC, *STRICT, "-c", *sources], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 0, result.stderr


def test_joint_identifiers_are_unique_after_rewriting():
    from serialdyn.c.codegen import joint_identifiers

    rows = [dict(a=0.3, alpha=0.0, d=0.0, theta=0.0, name=n) for n in ["q__3", "q-", "q_", "q.", "\u00e4" * 50, "\u00f6" * 50]]
    chain = sd.dh(rows, bodies=[sd.Body(mass=1.0)] * len(rows))
    names = joint_identifiers(chain)
    assert len(set(names)) == len(names) and all(re.fullmatch(r"\w{1,48}", x, re.A) for x in names), names


def test_a_parameter_name_that_is_no_identifier_is_refused_by_generate_c(tmp_path):
    """Descriptions refuse such names; a Chain assembled by hand meets generate_c's own check."""
    chain = sd.planar(1)
    eom = sd.derive(dataclasses.replace(chain, param_names=("a */ b",) + chain.param_names[1:]))
    with pytest.raises(sd.SerialdynError, match=r"^params\[0\]: 'a \*/ b' is not a C identifier"):
        sd.generate_c(eom, tmp_path, "arm")
