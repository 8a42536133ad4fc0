"""The README's first commands as a new user types them, each a real process on one fresh
Numba cache: the main job (``aofstsm``, the defaults) compiles the kernel once and says so; the
sweeps the README shows next load that kernel and print no compile notice.

A sweep that compiled again would cost the user 10-60 s and tell them "first run on this
machine" right after the main job compiled: the notice (app/startup.py) is printed exactly when a
kernel must compile, so its absence is the check.
"""

import os
import subprocess
import sys
from pathlib import Path

from aofstsm.app.startup import COMPILE_NOTICE, REASONS

README = Path(__file__).resolve().parents[1] / "README.md"
NOTICE = COMPILE_NOTICE.split("(")[0].strip()  # "compiling the simulation kernel"

#: The sweeps of the README, in the order it shows them (hydra.sweep.dir points into tmp).
SWEEPS = [
    "aofstsm --multirun experiment=fig2_beta",
    "aofstsm --multirun controller.beta=0.1,0.5,0.99 controller.nu=0.6,0.8",
]


def _aofstsm(args, cwd, cache):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-m", "aofstsm", *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,
        env=env,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout + proc.stderr


def test_the_readme_shows_these_sweeps():
    text = README.read_text()
    positions = [text.find(s) for s in SWEEPS]
    assert all(p >= 0 for p in positions), "the README's sweeps changed: update SWEEPS"
    assert positions == sorted(positions)


def test_first_sweep_after_the_main_job_does_not_compile(tmp_path):
    cache = tmp_path / "numba_cache"
    main = _aofstsm([f"hydra.run.dir={tmp_path / 'run'}"], tmp_path, cache)
    # The main job on an empty cache compiles, and says why: the check below can fail.
    assert f"{NOTICE} ({REASONS['empty']})" in main
    assert "(compiled)" in main
    for i, sweep in enumerate(SWEEPS):
        args = sweep.split()[1:] + [f"hydra.sweep.dir={tmp_path / f'sweep{i}'}"]
        out = _aofstsm(args, tmp_path, cache)
        assert NOTICE not in out, f"{sweep!r} compiled again after the main job:\n{out}"
        assert " 0 failed, 0 invalid" in out, out
