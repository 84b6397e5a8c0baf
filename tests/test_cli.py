"""The command line, run as a user runs it."""

import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).parent.parent / "examples"


def run(*args):
    return subprocess.run([sys.executable, "-m", "serialdyn.cli", *map(str, args)], capture_output=True, text=True)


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
