"""One way to run a study's independent jobs: inline, in a process pool, or on a Dask cluster.

The push table, the terrain table and the robot soak hand their jobs (cells, layouts, rollouts) to
:func:`run_each`, which calls ``on_result`` in completion order as each job finishes, so that the
caller can checkpoint it at once (a killed run keeps what it finished)."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Callable, Sequence


def run_each(fn: Callable[[Any], Any], items: Sequence[Any], on_result: Callable[[Any], None], *,
             workers: int | None = None, scheduler: Any = None,
             before_pool: Callable[[], None] | None = None) -> None:
    """``on_result(fn(item))`` for every item, in completion order.

    ``scheduler``: a Dask scheduler address (``tcp://host:8786``, a cluster object: a client of ours,
    closed at the end) or a ``distributed.Client`` (the caller's, left open). Else ``workers`` processes
    (default: the CPU count; ``workers=1`` runs in this process), ``before_pool`` called once before the
    pool forks (what the workers should inherit). ValueError: ``workers < 1``, or a scheduler without
    the ``dist`` extra."""
    if not items:
        return
    if scheduler is not None:
        try:
            from distributed import Client, as_completed as dask_completed
        except ImportError as exc:  # pragma: no cover - dist extra missing
            raise ValueError(f"--scheduler needs the 'dist' extra (dask, distributed): {exc}") from None
        # a distributed.Client (or alike) handed in is the caller's to close (a str has no .submit)
        own = isinstance(scheduler, str) or not hasattr(scheduler, "submit")
        client = Client(scheduler) if own else scheduler
        try:
            for fut in dask_completed(client.map(fn, list(items), pure=False)):
                on_result(fut.result())
        finally:
            if own:
                client.close()
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n < 1:
        raise ValueError(f"workers must be >= 1, got {n}")
    if n == 1:
        for item in items:
            on_result(fn(item))
        return
    if before_pool is not None:
        before_pool()
    with ProcessPoolExecutor(max_workers=n) as ex:
        for f in as_completed([ex.submit(fn, item) for item in items]):
            on_result(f.result())
