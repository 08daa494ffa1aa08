"""The interpreter lock is released while a run works, and Ctrl-C stops
it. No timing bound here is tight: the machine may be loaded."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import shoal

# About 6 s on an idle 2-core machine (10⁸ agent-steps): long enough to
# watch, short enough for a test.
LONG = "bench/law-b-ring-1000"


def test_a_python_thread_progresses_while_run_works():
    ticks = 0
    done = threading.Event()

    def count():
        nonlocal ticks
        while not done.is_set():
            ticks += 1
            time.sleep(0.001)

    worker = threading.Thread(target=count)
    worker.start()
    try:
        started = time.monotonic()
        r = shoal.run(LONG, set={"time.duration": 200.0})
        took = time.monotonic() - started
    finally:
        done.set()
        worker.join()
    assert r.summary["outcome"]["status"] == "completed"
    # Holding the lock, the run would have let the counter tick about
    # never; released, it ticks about once a millisecond (at least one
    # tick per 20 ms even on a busy machine).
    assert ticks >= took / 0.02, (ticks, took)


def test_ctrl_c_stops_a_long_run_with_keyboard_interrupt():
    script = textwrap.dedent(
        f"""
        import sys, time, shoal
        sc = shoal.load({LONG!r}, set={{"time.duration": 100000.0}})
        print("ready", flush=True)
        try:
            sc.run()
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(0)
        print("finished", flush=True)
        sys.exit(3)
        """
    )
    child = subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
    )
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(1.0)  # well into the run (it would take ~10 minutes)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
        stopped_in = time.monotonic() - sent
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0 and out.strip() == "interrupted", (child.returncode, out, err)
    # Within a second on an idle machine (the poll is every 20 ms, the
    # engine's stop latency smaller still); 10 s allows for a loaded one.
    assert stopped_in < 10.0, stopped_in
