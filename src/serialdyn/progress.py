"""Progress of long work (the C of a long chain, the compiler, printing many terms), shown
with tqdm on a terminal or in Jupyter and silent otherwise.

Shown when standard error is a terminal or the code runs in a Jupyter kernel; never when
the environment variable SERIALDYN_PROGRESS is 0 (or false, no, off); always when it is 1
(or true, yes, on). A ``progress=`` argument of True or False overrides both.
"""

import os
import sys
import threading
import time
from contextlib import contextmanager, suppress

ENV = "SERIALDYN_PROGRESS"
_OFF = {"0", "false", "no", "off"}
_ON = {"1", "true", "yes", "on"}
# A bar appears only once its work has run this long (seconds): short work stays quiet.
AFTER = 1.0


def enabled(progress=None):
    """Whether progress is shown: ``progress`` if given, else $SERIALDYN_PROGRESS, else
    whether standard error is a terminal or a Jupyter kernel runs the code."""
    if progress is not None:
        return bool(progress)
    setting = os.environ.get(ENV, "").strip().lower()
    if setting in _OFF or setting in _ON:
        return setting in _ON
    return _jupyter() or _terminal()


def _terminal():
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty and isatty())


def _jupyter():
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
    return type(shell).__name__ == "ZMQInteractiveShell"


def _tqdm():
    """tqdm's notebook widget in Jupyter when ipywidgets is there, else its text bar."""
    if _jupyter():
        with suppress(ImportError):
            import ipywidgets  # noqa: F401  (tqdm.notebook needs it)
            from tqdm.notebook import tqdm
            return tqdm
    from tqdm.std import tqdm
    return tqdm


def steps(iterable, description, total=None, progress=None, after=None):
    """``iterable``, with a bar counting its items when progress is shown, from ``after``
    seconds (default ``AFTER``) on."""
    if not enabled(progress):
        return iterable
    return _tqdm()(iterable, desc=description, total=total, leave=False, file=sys.stderr,
                   delay=AFTER if after is None else after)


@contextmanager
def running(description, progress=None, after=None):
    """A bar with the elapsed time while the block runs (one long call, such as the
    compiler), from ``after`` seconds (default ``AFTER``) on."""
    if not enabled(progress):
        yield
        return
    done = threading.Event()
    delay = AFTER if after is None else after
    ticker = threading.Thread(target=_tick, args=(description, delay, done, time.time()), daemon=True)
    ticker.start()
    try:
        yield
    finally:
        done.set()
        ticker.join()


def _tick(description, after, done, started):
    if done.wait(after):
        return
    with _tqdm()(desc=description, bar_format="{desc}: {elapsed}", leave=False, file=sys.stderr) as bar:
        bar.start_t = started   # the elapsed time of the call, not of the bar
        while not done.wait(0.25):
            bar.refresh()
