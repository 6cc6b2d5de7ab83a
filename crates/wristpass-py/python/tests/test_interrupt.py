"""Ctrl-C stops a long native call: the calling thread waits with the GIL released in short slices and runs
Python's signal handlers between them, the work stops at its next job, and the call raises
KeyboardInterrupt (never a pyo3 PanicException, which `except Exception` would miss)."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

#: Each child prints "ready" just before its long call (minutes of work on one thread), then
#: "interrupted SECONDS" if the call raised KeyboardInterrupt, "finished" if it ran to its end.
CHILDREN = {
    "campaign": """
        print("ready", flush=True)
        t = time.monotonic()
        try:
            wp.campaign(methods=["paper"], threads=1)  # the whole test set: some 60 000 trajectories
        except KeyboardInterrupt:
            print("interrupted", time.monotonic() - t, flush=True)
            sys.exit(0)
    """,
    "chunk": """
        options = wp._campaign._options(methods=["paper"], threads=1)
        rows = wp._native.campaign_plan(options)[0]
        print("ready", flush=True)
        t = time.monotonic()
        try:
            wp.run_chunk(options, rows)
        except KeyboardInterrupt:
            print("interrupted", time.monotonic() - t, flush=True)
            sys.exit(0)
    """,
    "plan": """
        print("ready", flush=True)
        t = time.monotonic()
        try:
            # 20 offsets: the test set alone is many seconds on one thread.
            wp._native.campaign_plan(wp._campaign._options(offsets_mm=list(range(20)), threads=1))
        except KeyboardInterrupt:
            print("interrupted", time.monotonic() - t, flush=True)
            sys.exit(0)
    """,
}


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")
@pytest.mark.parametrize("child", sorted(CHILDREN))
def test_ctrl_c_stops_a_long_call_with_keyboard_interrupt(child):
    code = "import sys, time\nimport wristpass as wp\n" + textwrap.dedent(CHILDREN[child]) + "print('finished')\n"
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    p = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.5)
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=20)
        waited = time.monotonic() - sent
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert "PanicException" not in err, err
    assert p.returncode == 0 and out.startswith("interrupted"), (out, err)
    # Far sooner than the work (minutes): the worker stopped at its next job.
    assert waited < 5.0, waited
