"""Where a sweep's chunks run: in this process, or on a Ray cluster.

An executor takes chunks (lists of validated configs of one structure) and yields
``(chunk index, results)`` as chunks finish. Each chunk is one :func:`aofstsm.simulate_batch`
call, i.e. one ``prange`` kernel call, wherever it runs.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence

from aofstsm.config import RunConfig
from aofstsm.result import Result


def simulate_chunk(configs: Sequence[RunConfig], threads: int | None = None) -> list[Result]:
    """Run one chunk as one kernel call (what every executor's worker does)."""
    from aofstsm.engine import simulate_batch

    return list(simulate_batch(list(configs), threads=threads))


class LocalExecutor:
    """Chunks one after another in this process, each over all Numba threads."""

    name = "local"

    def __init__(self, threads: int | None = None):
        self.threads = threads

    @property
    def slots(self) -> int:
        return 1

    @property
    def threads_per_slot(self) -> int:
        import numba

        return self.threads or numba.get_num_threads()

    def run(self, chunks: Iterable[Sequence[RunConfig]]) -> Iterator[tuple[int, list[Result]]]:
        for index, chunk in enumerate(chunks):
            yield index, simulate_chunk(chunk, self.threads)

    def close(self) -> None:
        pass


class RayExecutor:
    """Chunks as Ray tasks, one kernel call per task, on a cluster or a local Ray.

    Parameters
    ----------
    address : str, optional
        ``ray.init(address=...)``: ``"auto"`` or ``"ray://head:10001"`` for a running cluster.
        None starts a local Ray (with ``num_cpus`` CPUs) and shuts it down afterwards.
    num_cpus : int, optional
        CPUs of the local Ray (ignored with an address).
    cpus_per_task : int
        CPUs Ray reserves per task; the task runs the kernel on that many Numba threads.
    init_kwargs : dict, optional
        More arguments for ``ray.init`` (e.g. ``runtime_env``).
    """

    name = "ray"

    def __init__(self, address=None, num_cpus=None, cpus_per_task=1, init_kwargs=None):
        import ray

        self.ray = ray
        self.cpus_per_task = int(cpus_per_task)
        self._started = False
        if not ray.is_initialized():
            kwargs = {"include_dashboard": False, "logging_level": "WARNING"}
            kwargs.update(dict(init_kwargs or {}))
            if address is None:
                kwargs.setdefault("num_cpus", num_cpus)
            ray.init(address=address, **kwargs)
            self._started = True
        self._remote = ray.remote(num_cpus=self.cpus_per_task)(simulate_chunk)

    @property
    def slots(self) -> int:
        cpus = int(self.ray.cluster_resources().get("CPU", 1))
        return max(1, cpus // self.cpus_per_task)

    @property
    def threads_per_slot(self) -> int:
        return self.cpus_per_task

    def run(self, chunks: Iterable[Sequence[RunConfig]]) -> Iterator[tuple[int, list[Result]]]:
        ray = self.ray
        pending: dict = {}
        limit = 2 * self.slots  # bounded in flight: finished chunks are written, not hoarded
        source = enumerate(chunks)
        exhausted = False
        while pending or not exhausted:
            while not exhausted and len(pending) < limit:
                try:
                    index, chunk = next(source)
                except StopIteration:
                    exhausted = True
                    break
                pending[self._remote.remote(list(chunk), self.cpus_per_task)] = index
            if not pending:
                break
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                yield pending.pop(ref), ray.get(ref)

    def close(self) -> None:
        if self._started:
            self.ray.shutdown()
            self._started = False


def make_executor(kind: str = "local", threads=None, ray_options=None):
    """An executor by name: ``"local"`` or ``"ray"`` (options: :class:`RayExecutor`)."""
    if kind == "local":
        return LocalExecutor(threads)
    if kind == "ray":
        try:
            import ray  # noqa: F401
        except ImportError as err:
            raise RuntimeError("executor = 'ray' needs Ray: pip install 'aofstsm[ray]'") from err
        return RayExecutor(**dict(ray_options or {}))
    raise ValueError(f"executor = {kind!r} is not allowed: 'local' or 'ray'")
