"""Figures drawn in parallel processes: the same figures, in order, errors raised."""

from functools import partial

import pytest

from dra_report.report.figures.pool import PLOT_WORKERS_ENV, draw_all, plot_workers


def fails() -> None:
    raise RuntimeError("job failed")


@pytest.fixture
def one_thread(monkeypatch):
    """As in the command line's process: other tests of the suite leave threads running."""
    from dra_report.report.figures import pool

    monkeypatch.setattr(pool.threading, "active_count", lambda: 1)


def test_plot_workers_from_the_environment(monkeypatch, one_thread):
    monkeypatch.delenv(PLOT_WORKERS_ENV, raising=False)
    assert plot_workers(10) == 1  # one process unless asked for more
    monkeypatch.setenv(PLOT_WORKERS_ENV, "3")
    assert plot_workers(10) == 3 and plot_workers(2) == 2 and plot_workers(0) == 1
    monkeypatch.setenv(PLOT_WORKERS_ENV, "1")
    assert plot_workers(10) == 1
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv(PLOT_WORKERS_ENV, bad)
        with pytest.raises(ValueError, match=f"{PLOT_WORKERS_ENV} must be a whole number"):
            plot_workers(4)


def test_draw_all_keeps_the_order_and_raises_a_failed_job(monkeypatch, one_thread):
    monkeypatch.setenv(PLOT_WORKERS_ENV, "2")
    assert draw_all([partial(pow, 2, k) for k in range(7)]) == [2**k for k in range(7)]
    with pytest.raises(RuntimeError, match="job failed"):
        draw_all([partial(pow, 2, 1), fails])


@pytest.mark.slow
def test_figures_drawn_in_two_processes_are_the_same_bytes(monkeypatch, example_cell, one_thread):
    from dra_report.report import figures
    from tests.test_report import short_assessment

    a = short_assessment(example_cell)
    jobs = [partial(figures.scene_figures, a), partial(figures.ssm_figure, a)]
    monkeypatch.setenv(PLOT_WORKERS_ENV, "1")
    alone = draw_all(jobs)
    monkeypatch.setenv(PLOT_WORKERS_ENV, "2")
    assert plot_workers(len(jobs)) == 2  # the parallel path is the one tested
    parallel = draw_all(jobs)
    assert [f.png for f in parallel[0]] == [f.png for f in alone[0]]
    assert parallel[1].png == alone[1].png and parallel[1].caption == alone[1].caption
