import warnings

import pytest


@pytest.fixture(autouse=True)
def _quiet_gymnasium_advice():
    # check_env advises normalised, bounded spaces; twinlab's spaces are the plants' own
    # physical units and limits, on purpose.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*(normalized|infinity|spec).*")
        yield


def interrupted(script, after, env=None, timeout=120):
    """Runs ``script`` in a fresh Python, which prints ``started`` when it is ready, sends it
    SIGINT ``after`` seconds later, and returns ``(returncode, stdout, seconds from the
    signal to the exit)``."""
    import signal
    import subprocess
    import sys
    import time

    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().strip() == "started"
    time.sleep(after)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=timeout)
    return p.returncode, out, time.monotonic() - sent
