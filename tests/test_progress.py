"""Progress bars: shown on request, on a terminal or in Jupyter; silent otherwise or when
switched off; never in the way of a result."""

import os
import subprocess
import sys
import time

import pytest

from serialdyn import progress


@pytest.fixture
def no_setting(monkeypatch):
    monkeypatch.delenv(progress.ENV, raising=False)


def test_silent_when_output_is_not_a_terminal(no_setting):
    # pytest captures standard error: it is not a terminal
    assert not progress.enabled()
    items = [1, 2, 3]
    assert progress.steps(items, "work") is items


@pytest.mark.parametrize("setting, shown", [("0", False), ("off", False), ("False", False), ("1", True),
                                            ("yes", True), ("", False)])
def test_the_environment_switch(monkeypatch, setting, shown):
    monkeypatch.setenv(progress.ENV, setting)
    assert progress.enabled() is shown


def test_the_argument_wins_over_the_environment(monkeypatch):
    monkeypatch.setenv(progress.ENV, "0")
    assert progress.enabled(True)
    monkeypatch.setenv(progress.ENV, "1")
    assert not progress.enabled(False)


def test_steps_counts_the_items_on_standard_error(capsys):
    assert list(progress.steps(range(3), "counting", progress=True, after=0)) == [0, 1, 2]
    assert "counting" in capsys.readouterr().err
    assert list(progress.steps(range(3), "quick", progress=True)) == [0, 1, 2]
    assert capsys.readouterr().err == ""      # done before the bar's delay


def test_running_shows_the_elapsed_time_only_past_its_delay(capsys):
    with progress.running("quick", progress=True, after=5):
        pass
    assert capsys.readouterr().err == ""
    with progress.running("long call", progress=True, after=0.05):
        time.sleep(0.4)
    assert "long call: 00:0" in capsys.readouterr().err


def test_running_passes_the_block_s_exception_through():
    with pytest.raises(KeyError):
        with progress.running("failing", progress=True, after=0):
            raise KeyError("x")


def _generate(setting):
    code = ("import tempfile, serialdyn as sd, serialdyn.progress; serialdyn.progress.AFTER = 0; "
            "sd.generate_c(sd.derive(sd.planar(2)), tempfile.mkdtemp(), 'arm', functions=['gravity', 'h'])")
    env = {k: v for k, v in os.environ.items() if k != progress.ENV}
    if setting is not None:
        env[progress.ENV] = setting
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)


def test_generate_c_shows_its_functions_when_asked_and_is_silent_in_a_pipe():
    shown = _generate("1")
    assert shown.returncode == 0 and "C of arm" in shown.stderr and "/2 " in shown.stderr
    quiet = _generate(None)
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_the_compiler_shows_its_elapsed_time_when_asked(tmp_path):
    code = ("import serialdyn as sd, serialdyn.progress; serialdyn.progress.AFTER = 0; "
            f"sd.derive(sd.planar(1)).compile(cache={str(tmp_path)!r})")
    env = {**os.environ, progress.ENV: "1"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    assert "compiling model.c: 00:0" in result.stderr
