"""Drawing a report's figures in parallel processes.

A figure is drawn by Agg in pure Python and C, one core each; the demo's 30-odd figures take
most of a core for several seconds. :func:`draw_all` runs the drawing jobs in worker
processes started by a fork server (``forkserver``: the workers fork from a fresh process,
never from this one, whose OpenMP runtime must not be forked); each job (a function and its
arguments, e.g. an assessment) is pickled on the way in and its figures (PNG bytes) on the
way out. The bytes are those of drawing in one process: every figure depends on its own
inputs only.

Opt-in: the environment variable ``DRA_REPORT_PLOT_WORKERS`` sets the number of processes;
unset or ``1``, the figures are drawn in this process. On the 2-core machine of the
benchmark, shared by other jobs, two processes drew the demo's scene figures in 19 s against
12 to 14 s in one (each worker imports matplotlib and the robot model again), so one process
is the default. Parallel only where it is safe: a platform with ``forkserver``, the main
thread of the main process, no other Python thread running (a Dask worker draws in one
process) and more than one job.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, TypeVar

__all__ = ["PLOT_WORKERS_ENV", "draw_all", "plot_workers"]

T = TypeVar("T")

#: Environment variable with the number of drawing processes.
PLOT_WORKERS_ENV = "DRA_REPORT_PLOT_WORKERS"


def plot_workers(n_jobs: int) -> int:
    """How many processes :func:`draw_all` uses for ``n_jobs`` jobs (1: this process only).

    Raises:
        ValueError: ``DRA_REPORT_PLOT_WORKERS`` is not a whole number >= 1.
    """
    given = os.environ.get(PLOT_WORKERS_ENV, "").strip()
    if given:
        if not given.isdigit() or int(given) < 1:
            raise ValueError(f"{PLOT_WORKERS_ENV} must be a whole number >= 1, got {given!r}")
        wanted = int(given)
    else:
        wanted = 1
    safe = (
        "forkserver" in multiprocessing.get_all_start_methods()
        and threading.current_thread() is threading.main_thread()
        and threading.active_count() == 1
        and multiprocessing.parent_process() is None
    )
    return max(1, min(wanted, n_jobs)) if safe else 1


def _run(job: Callable[[], Any]) -> Any:
    return job()


def draw_all(jobs: Sequence[Callable[[], T]]) -> list[T]:
    """Run the drawing ``jobs`` and return their results in order.

    Each job is called without arguments; in parallel it must pickle (a module-level function,
    or a :func:`functools.partial` of one with picklable arguments). In :func:`plot_workers`
    processes when that is more than one, else one after the other in this process. An
    exception of a job is raised here.
    """
    workers = plot_workers(len(jobs))
    if workers <= 1:
        return [job() for job in jobs]
    context = multiprocessing.get_context("forkserver")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        return list(pool.map(_run, jobs))
