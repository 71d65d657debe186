"""Files a user can trust: written whole or not at all; interrupted commands exit cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from reorient.files import atomic_path, write_csv


def test_atomic_path_replaces_on_success_and_leaves_the_old_file_on_failure(tmp_path):
    target = tmp_path / "sub" / "table.csv"
    with atomic_path(target) as tmp:
        tmp.write_text("old\n")
    assert target.read_text() == "old\n"
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        tmp.write_text("half a ne")
        raise KeyboardInterrupt
    assert target.read_text() == "old\n"  # untouched, and no temporary file left behind
    assert sorted(p.name for p in target.parent.iterdir()) == ["table.csv"]


def test_write_csv(tmp_path):
    import pandas as pd

    path = write_csv(pd.DataFrame({"a (m)": [1.0, 2.0]}), tmp_path / "t.csv", index=False)
    assert path.read_text().splitlines() == ["a (m)", "1.0", "2.0"]


@pytest.mark.parametrize(("sig", "code", "word"), [(signal.SIGINT, 130, "interrupted"),
                                                   (signal.SIGTERM, 143, "terminated")])
def test_interrupted_command_exits_with_one_line_and_no_partial_files(tmp_path, sig, code, word):
    # the studies command writes CSV + PNG for a while; interrupt it mid-run
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "reorient", "studies", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(Path(tmp_path).glob("*.csv")):
        time.sleep(0.05)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the command finished before the signal arrived")
    assert proc.returncode == code
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines[-1].startswith(word) and "Traceback" not in err
    assert not [p for p in Path(tmp_path).iterdir() if p.name.startswith(".")]  # no temporaries
