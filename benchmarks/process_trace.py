"""Where a cold run's CPU time goes, process by process: start, end and CPU seconds of the
command and of every process it starts (kernel-compile children, figure workers).

    python -m benchmarks.process_trace                  # a cold `aofstsm experiment=paper`
    python -m benchmarks.process_trace -- aofstsm T=1   # any command, in fresh caches

The command runs with a fresh, empty Numba cache and kernel directory (and, for the default
command, a fresh output directory); ``/proc`` is read every ``--every`` seconds, so a process
that lives less than that may be missed and the times are good to about that. Linux only. The
first seconds with one process busy and the other core idle, or a tail where one worker draws
alone, are what a change to the cold start can win; the CPU column is what it can save. Not a
test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

TICKS = os.sysconf("SC_CLK_TCK")


def _stat(pid: int) -> tuple[int, float] | None:
    """(parent pid, CPU seconds) of ``pid`` from /proc, None once it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return int(fields[1]), (int(fields[11]) + int(fields[12])) / TICKS


def _command(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().replace(b"\0", b" ").decode(errors="replace").strip()
    except OSError:
        return "?"


def trace(command: list[str], every: float = 0.25) -> list[dict]:
    """Run ``command`` in fresh caches; one row per process of its tree."""
    fresh = tempfile.mkdtemp(prefix="aofstsm-trace-")
    env = dict(
        os.environ,
        NUMBA_CACHE_DIR=os.path.join(fresh, "numba"),
        AOFSTSM_KERNEL_DIR=os.path.join(fresh, "kernels"),
    )
    start = time.monotonic()
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, cwd=fresh)
    seen: dict[int, dict] = {}
    while True:
        now = time.monotonic() - start
        tree = {proc.pid}
        stats = {}
        for name in os.listdir("/proc"):
            if name.isdigit() and (s := _stat(int(name))) is not None:
                stats[int(name)] = s
        grew = True
        while grew:  # the descendants of the command, however deep
            found = {pid for pid, (ppid, _) in stats.items() if ppid in tree}
            grew = not found <= tree
            tree |= found
        for pid in tree & stats.keys():
            row = seen.setdefault(pid, {"pid": pid, "start": now, "command": _command(pid)})
            row["end"], row["cpu"] = now, stats[pid][1]
        if proc.poll() is not None:
            break
        time.sleep(every)
    rows = sorted(seen.values(), key=lambda r: r["start"])
    for r in rows:
        r["wall"] = time.monotonic() - start if r["pid"] == proc.pid else None
    return rows


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--every", type=float, default=0.25, help="seconds between readings")
    parser.add_argument("command", nargs="*", help="the command (default: the paper study)")
    a = parser.parse_args(argv)
    command = a.command or [
        sys.executable,
        "-m",
        "aofstsm",
        "experiment=paper",
        "hydra.run.dir=out",
    ]
    rows = trace(command, a.every)
    total = sum(r["cpu"] for r in rows)
    print(f"{' '.join(command)}: {rows[0]['wall']:.1f} s wall, {total:.1f} s CPU in all")
    for r in rows:
        print(
            f"  start {r['start']:6.1f} s  end {r['end']:6.1f} s  CPU {r['cpu']:6.1f} s  "
            f"{r['command'][:70]}"
        )
    return rows


if __name__ == "__main__":
    main()
