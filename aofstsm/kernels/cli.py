"""``aofstsm-kernels``: list, show and clear the generated kernels of the kernel directory.

    aofstsm-kernels list              one line per kernel: key, members, size, age
    aofstsm-kernels show KEY          print a kernel's generated source (KEY, a prefix of it,
                                      or the file name a traceback names)
    aofstsm-kernels clear [--yes]     remove the kernels and their Numba cache files

Only files this package writes are listed or removed (``aofstsm_kernel_*`` in the kernel
directory, its ``__pycache__`` and its place under ``$NUMBA_CACHE_DIR``; ``aofstsm_imports.json``).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

from aofstsm.kernels import cache
from aofstsm.kernels.codegen import HEADER


def _kernels(directory: pathlib.Path) -> list[pathlib.Path]:
    return sorted(directory.glob(cache.KERNEL_GLOB + ".py"), key=lambda p: p.name)


def _members(path: pathlib.Path) -> str:
    try:
        with open(path, encoding="utf-8") as fh:
            first = fh.readline()
        if first.startswith(HEADER):
            m = json.loads(first[len(HEADER) :])
            # The plant's non-idealities are in the header only when on (codegen.source).
            extras = "".join(f" +{x}" for x in ("friction", "payload", "pulse") if m.get(x))
            return (
                f"controller={','.join(m['controller'])} observer={','.join(m['observer'])} "
                f"trajectory={m['trajectory']} plant={m['plant']} memory={m['memory']}{extras}"
            )
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError):
        pass
    return "(unreadable: damaged, it is rewritten on next use)"


def _size(nbytes: int) -> str:
    for unit in ("B", "KiB", "MiB"):
        if nbytes < 1024 or unit == "MiB":
            return f"{nbytes:.0f} {unit}" if unit == "B" else f"{nbytes:.1f} {unit}"
        nbytes /= 1024
    return ""


def _age(seconds: float) -> str:
    for unit, span in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= span:
            return f"{seconds / span:.0f} {unit}"
    return f"{seconds:.0f} s"


def _find(directory: pathlib.Path, key: str) -> pathlib.Path | None:
    key = pathlib.Path(key).name.removesuffix(".py").removeprefix("aofstsm_kernel_")
    found = [p for p in _kernels(directory) if p.stem[len("aofstsm_kernel_") :].startswith(key)]
    return found[0] if len(found) == 1 and key else None


def _stray(directory: pathlib.Path) -> list[pathlib.Path]:
    """Our files that belong to no kernel module: Numba entries of removed kernels, temporaries."""
    out = sorted(directory.glob(".tmp-*.py")) + sorted(directory.glob(".tmp-*.json"))
    out += [p for p in [directory / cache._IMPORTS_FILE] if p.is_file()]
    stems = {p.stem for p in _kernels(directory)}
    for d in cache.numba_dirs(directory):
        if d.is_dir():
            out += sorted(
                p
                for p in d.glob(cache.KERNEL_GLOB)
                if p.is_file() and p.name.split(".")[0] not in stems
            )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="aofstsm-kernels", description="List, show and clear aofstsm's generated kernels."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="one line per kernel: key, members, size, age")
    show = sub.add_parser("show", help="print a kernel's generated source")
    show.add_argument("key", help="the kernel's key, a prefix of it, or its file name")
    clear = sub.add_parser("clear", help="remove every kernel and its Numba cache files")
    clear.add_argument("--yes", action="store_true", help="do not ask")
    args = parser.parse_args(argv)

    directory = cache.kernel_dir()
    if directory is None:
        print("aofstsm-kernels: no usable kernel directory (see the line above)", file=sys.stderr)
        return 1

    if args.command == "list":
        kernels = _kernels(directory)
        print(f"{len(kernels)} kernels in {directory}")
        now = time.time()
        for path in kernels:
            files = cache.module_files(path)
            size = sum(p.stat().st_size for p in files)
            age = now - path.stat().st_mtime
            key = path.stem.removeprefix("aofstsm_kernel_")
            print(f"{key}  {_members(path)}  {_size(size)}  {_age(age)}")
        return 0

    if args.command == "show":
        path = _find(directory, args.key)
        if path is None:
            keys = [p.stem.removeprefix("aofstsm_kernel_") for p in _kernels(directory)]
            print(
                f"aofstsm-kernels: key {args.key!r} names no single kernel in {directory}; "
                f"known: {keys}",
                file=sys.stderr,
            )
            return 2
        sys.stdout.write(path.read_text(encoding="utf-8", errors="replace"))
        return 0

    files = [f for p in _kernels(directory) for f in cache.module_files(p)] + _stray(directory)
    if not files:
        print(f"no kernels in {directory}")
        return 0
    what = f"{len(files)} files ({_size(sum(p.lstat().st_size for p in files))}) in {directory}"
    if not args.yes:
        if not sys.stdin.isatty():
            print(f"would remove {what}: pass --yes", file=sys.stderr)
            return 1
        if input(f"remove {what}? [y/N] ").strip().lower() not in ("y", "yes"):
            return 1
    for p in files:
        p.unlink(missing_ok=True)
    print(f"removed {what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
