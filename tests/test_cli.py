"""The command line, run as a user runs it."""

import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).parent.parent / "examples"


def run(*args):
    return subprocess.run([sys.executable, "-m", "serialdyn.cli", *map(str, args)], capture_output=True, text=True)


def test_python_dash_m_serialdyn_is_the_command():
    result = subprocess.run([sys.executable, "-m", "serialdyn", "--version"], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.startswith("serialdyn ")
    result = subprocess.run([sys.executable, "-m", "serialdyn", "show"], capture_output=True, text=True)
    assert result.returncode == 2 and "required: DESCRIPTION" in result.stderr


def test_show_prints_every_term():
    result = run("show", EXAMPLES / "planar3r.toml")
    assert result.returncode == 0, result.stderr
    names = [line.split(" = ")[0] for line in result.stdout.splitlines()]
    assert names == ([f"I[{i},{j}]" for i in (1, 2, 3) for j in (1, 2, 3)]
                     + [f"{term}{i}" for term in ("h", "gamma", "gravity", "friction", "tau") for i in (1, 2, 3)]
                     + ["T", "V"])
    assert "m3" in result.stdout and "theta2" in result.stdout


def test_shown_text_reads_back_as_formulas_the_checker_accepts():
    import serialdyn as sd

    result = run("show", EXAMPLES / "planar3r.toml")
    formulas = dict(line.split(" = ", 1) for line in result.stdout.splitlines())
    assert formulas["I[3,3]"] == "I3 + 1/4 m3 a3^2"
    report = sd.check(sd.derive(sd.load(EXAMPLES / "planar3r.toml")), formulas)
    assert report.wrong == [] and len(report.ok) == len(formulas)


def test_show_raw_and_latex():
    raw = run("show", EXAMPLES / "planar3r.toml", "I[3,3]", "--raw")
    assert raw.returncode == 0 and "@" in raw.stdout
    latex = run("show", EXAMPLES / "planar3r.toml", "I[3,3]", "--latex")
    assert latex.stdout.strip() == r"I[3,3] = I_{3} + \frac{1}{4} m_{3} a_{3}^{2}"


def test_show_one_entry():
    result = run("show", EXAMPLES / "planar3r.toml", "I[3,3]")
    assert result.returncode == 0, result.stderr
    lhs, rhs = result.stdout.strip().split(" = ")
    assert lhs == "I[3,3]" and "theta" not in rhs and "I3" in rhs and "m3" in rhs


def test_bad_input_is_one_line_and_status_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('type = "dh"\n[[links]]\na = 0\nalpha = 0\nd = 0\ntheta = 0\nmass = -1\n')
    for args in (("show", bad), ("show", tmp_path / "missing.toml"), ("show", EXAMPLES / "planar3r.toml", "I9"),
                 ("show", EXAMPLES / "planar3r.toml", "tau" + "1" * 5000),   # past int()'s digits
                 ("derive", bad, "--out", tmp_path / "out")):
        result = run(*args)
        assert result.returncode == 2, (args, result.stderr)
        assert len(result.stderr.strip().splitlines()) == 1 and result.stderr.startswith("serialdyn: error: ")
        assert result.stdout == ""
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_show_a_urdf_with_tip_and_snap():
    from pin_oracle import EXAMPLE_ROBOTS

    xarm = EXAMPLE_ROBOTS / "xarm_description/urdf/xarm7.urdf"
    exact = run("show", xarm, "T", "--tip", "link5", "--raw")
    snapped = run("show", xarm, "T", "--tip", "link5", "--snap", "1e-5", "--raw")
    assert exact.returncode == 0 and snapped.returncode == 0, exact.stderr + snapped.stderr
    # The xArm writes right angles as 1.5708: snapping them removes operations.
    assert len(snapped.stdout) < len(exact.stdout)


def assert_one_error_line(result, *words):
    assert result.returncode == 2, result.stderr
    assert len(result.stderr.splitlines()) == 1 and result.stderr.startswith("serialdyn: error: "), result.stderr
    assert all(w in result.stderr for w in words), result.stderr
    assert "Traceback" not in result.stderr


def test_options_stand_anywhere(tmp_path, capsys):
    from pin_oracle import EXAMPLE_ROBOTS

    from serialdyn.cli import main

    planar = str(EXAMPLES / "planar3r.toml")
    expected = r"I[3,3] = I_{3} + \frac{1}{4} m_{3} a_{3}^{2}"
    for args in ((planar, "--latex", "I[3,3]"), ("--latex", planar, "I[3,3]"), (planar, "I[3,3]", "--latex")):
        assert main(["show", *args]) == 0
        assert capsys.readouterr().out.strip() == expected, args
    xarm = str(EXAMPLE_ROBOTS / "xarm_description/urdf/xarm7.urdf")
    assert main(["show", xarm, "--tip", "link2", "I[2,2]", "--raw"]) == 0
    assert capsys.readouterr().out.startswith("I[2,2] = ")
    assert main(["derive", "--out", str(tmp_path), planar, "--name", "p3"]) == 0
    assert (tmp_path / "p3.c").is_file() and capsys.readouterr().out.split() == [str(tmp_path / "p3.h"),
                                                                                 str(tmp_path / "p3.c")]


def test_version_and_help_read_as_a_tool_s():
    import serialdyn as sd

    version = run("--version")
    assert version.returncode == 0 and version.stdout.strip() == f"serialdyn {sd.__version__}"
    top = run("--help")
    assert top.returncode == 0 and "`" not in top.stdout and "derive" in top.stdout and "show" in top.stdout
    assert top.stdout.startswith("usage: serialdyn")
    show = run("show", "--help")
    assert "--strict" in show.stdout and "forward_dynamics" not in show.stdout


def test_strict_refuses_what_otherwise_loads_with_a_one_line_warning(tmp_path):
    impossible = tmp_path / "impossible.toml"   # Izz = 3 > Ixx + Iyy = 2: no rigid body has it
    impossible.write_text('type = "dh"\n[[links]]\na = 1\nalpha = 0\nd = 0\ntheta = 0\nmass = 1\n'
                          'inertia = [1, 1, 3, 0, 0, 0]\n')
    lenient = run("show", impossible, "I[1,1]")
    assert lenient.returncode == 0 and lenient.stdout.startswith("I[1,1] = "), lenient.stderr
    assert len(lenient.stderr.splitlines()) == 1 and lenient.stderr.startswith("serialdyn: warning: ")
    assert "triangle inequality" in lenient.stderr
    assert_one_error_line(run("show", impossible, "--strict"), "triangle inequality")
    assert_one_error_line(run("derive", impossible, "--strict", "--out", tmp_path / "out"), "triangle inequality")
    assert not (tmp_path / "out").exists()


def test_a_description_s_name_too_long_for_the_file_system_is_one_error_line(tmp_path):
    for suffix in (".toml", ".urdf", ".xml"):
        assert_one_error_line(run("show", tmp_path / ("a" * 5000 + suffix)), "cannot be read (File name too long)")


def test_bad_out_or_name_is_refused_before_anything_is_written(tmp_path):
    import os

    planar = EXAMPLES / "planar3r.toml"
    a_file = tmp_path / "a_file"
    a_file.write_text("kept")
    cases = [(("--out", a_file), "is not a directory"), (("--out", a_file / "sub"), "is not a directory"),
             (("--out", tmp_path / "out", "--name", "../evil"), "--name"),
             (("--out", tmp_path / "out", "--name", "/abs"), "--name"),
             (("--out", tmp_path / "out", "--name", ""), "--name"),
             (("--out", tmp_path / "out", "--name", "a" * 300), "at most 64 ASCII letters"),
             (("--out", tmp_path / ("o" * 5000)), "(File name too long)")]
    if sys.platform.startswith("linux"):    # a place nobody may write, root included
        cases.append((("--out", "/proc/serialdyn/out"), "--out"))
    if os.geteuid() != 0:
        read_only = tmp_path / "read_only"
        read_only.mkdir(mode=0o555)
        cases.append((("--out", read_only), "not writable"))
    for args, words in cases:
        assert_one_error_line(run("derive", planar, *args), words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"] + (["read_only"] if os.geteuid() != 0 else [])
    assert a_file.read_text() == "kept"
    default = tmp_path / "not-an-identifier.toml"
    default.write_text(planar.read_text())
    assert_one_error_line(run("derive", default, "--out", tmp_path / "out"), "--name (default: the file's stem)")
    assert not (tmp_path / "out").exists()


def test_a_directory_in_the_way_leaves_the_old_files_alone(tmp_path):
    (tmp_path / "p3.h").write_text("old header")
    (tmp_path / "p3.c").mkdir()
    assert_one_error_line(run("derive", EXAMPLES / "planar3r.toml", "--out", tmp_path, "--name", "p3"),
                          "p3.c", "is not a file")
    assert (tmp_path / "p3.h").read_text() == "old header"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p3.c", "p3.h"]


def test_a_failed_move_puts_back_every_file_it_replaced(tmp_path, monkeypatch):
    import os

    from serialdyn import cli

    staging, out = tmp_path / ".staging", tmp_path / "out"
    staging.mkdir()
    out.mkdir()
    for name in ("m.h", "m.c"):
        (staging / name).write_text("new")
        (out / name).write_text("old")
    replace = os.replace

    def failing(source, target):
        if Path(source) == staging / "m.c":
            raise OSError(28, "No space left on device")
        replace(source, target)

    monkeypatch.setattr(cli.os, "replace", failing)
    try:
        cli._publish([staging / "m.h", staging / "m.c"], out)
    except OSError:
        pass
    else:
        raise AssertionError("the move did not fail")
    assert {p.name: p.read_text() for p in out.iterdir()} == {"m.h": "old", "m.c": "old"}


def derive_and_signal(tmp_path, out, signum):
    """`serialdyn derive` of a 30-link chain (seconds), sent ``signum`` while it writes its staging directory."""
    import signal
    import time

    chain = tmp_path / "long.toml"
    chain.write_text('type = "planar"\nn = 30\n')
    process = subprocess.Popen([sys.executable, "-m", "serialdyn.cli", "derive", str(chain), "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob("**/.serialdyn-*")) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    assert process.poll() is None, "derive ended before it staged anything"
    process.send_signal(signum)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == -signum, (process.returncode, stderr)
    assert stdout == "" and "Traceback" not in stderr, stderr


def test_sigterm_leaves_the_old_files_and_nothing_hidden(tmp_path):
    import signal

    out = tmp_path / "out"
    out.mkdir()
    for name in ("long.h", "long.c"):
        (out / name).write_text("old")
    derive_and_signal(tmp_path, out, signal.SIGTERM)
    assert {p.name: p.read_text() for p in out.iterdir()} == {"long.h": "old", "long.c": "old"}


def test_sigint_leaves_no_directory_it_made(tmp_path):
    import signal

    derive_and_signal(tmp_path, tmp_path / "made" / "out", signal.SIGINT)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml"]


def test_a_closed_pipe_ends_the_output_quietly():
    from pin_oracle import EXAMPLE_ROBOTS

    panda = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"     # --raw: 190 kB, more than a pipe holds
    process = subprocess.Popen([sys.executable, "-m", "serialdyn.cli", "show", str(panda), "--tip", "panda_hand",
                                "--raw"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stdout.readline().startswith("I[1,1] = ")
    process.stdout.close()      # as `| head -1` does
    assert process.wait(timeout=120) == 0 and process.stderr.read() == ""
