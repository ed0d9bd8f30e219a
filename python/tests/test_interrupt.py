"""Ctrl-C stops a run: the GIL is released during it and the signal is honoured."""

import json
import signal
import subprocess
import sys
import textwrap
import time


def test_ctrl_c_interrupts_a_long_run(tmp_path):
    out = tmp_path / "run"
    script = textwrap.dedent(f"""
        import sys, wormesh
        print("started", flush=True)
        try:
            wormesh.simulate("fig9a", engine="shape-inertial", cycles=500, out={str(out)!r})
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        sys.exit(0)
    """)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None and p.stdout.readline().strip() == "started"
    time.sleep(2.0)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    code = p.wait(timeout=30)
    assert code == 3, p.stdout.read()
    assert time.monotonic() - sent < 5.0
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "interrupted"
