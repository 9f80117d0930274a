"""The example script runs (Table 1 printed, the W1 map drawn on a small grid to a PNG
in a temp dir), and Ctrl-C interrupts a long map."""

import os
import pathlib
import signal
import subprocess
import sys
import time

from conftest import REPO

SCRIPT = REPO / "examples" / "python" / "table1_and_w1.py"


def test_example_script(tmp_path):
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--n", "40", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    text = out.stdout
    # Table 1, case 1: V_f = [5.086, 2.000, 0.873], dq_corr = [0, 0.707, -3.305, -0.707]
    assert "V_f     = [5.086 2.    0.873]" in text
    assert "dq_corr = [ 0.     0.707 -3.305 -0.707]" in text
    assert text.count("verdict: full") == 2 and text.count("verdict: partial") == 2
    assert "W1 (40 x 40 poses, 30 failure sets each)" in text
    png = tmp_path / "w1-sigma-min.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ctrl_c_interrupts_map():
    code = (
        "import parafault, sys\n"
        "r = parafault.load('paper-3prpr')\n"
        "print('start', flush=True)\n"
        "try:\n"
        "    r.map((-1.5, 1.5, 4000), (-1.2, 1.2, 4000), -0.5, [1, 2, 0.873], threads=1)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n"
        "print('finished', flush=True)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    time.sleep(0.5)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    rc = p.wait(timeout=60)
    waited = time.perf_counter() - t0
    rest = p.stdout.read()
    assert rc == 3 and "interrupted" in rest, (rc, rest)
    # 16M poses take far longer; the interrupt lands at the next batch
    assert waited < 10, waited
