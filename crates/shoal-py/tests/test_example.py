"""examples/python/fig5.py runs and writes its figure."""

import os
import subprocess
import sys

from conftest import ROOT


def test_the_fig5_example_plots(tmp_path):
    out = tmp_path / "fig5.png"
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples/python/fig5.py"), str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert p.returncode == 0, p.stderr
    assert "5 followers, outcome completed" in p.stdout, p.stdout
    with open(out, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 20_000  # two panels of lines, not a blank page
