"""``lawden sweep STUDY.toml``: run a parameter study (process pool, or Dask on request)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer


def sweep(
    study_file: Annotated[Path, typer.Argument(help="Study TOML file ([study], [base], [[parameter]]).")],
    workers: Annotated[int | None, typer.Option("--workers", "-w", min=1,
                                                help="Local worker processes (default: CPU count).")] = None,
    scheduler: Annotated[str | None, typer.Option("--scheduler",
                                                  help="Dask scheduler address (needs the [dask] extra).")] = None,
    local_cluster: Annotated[int | None, typer.Option("--local-cluster", min=1,
                                                      help="Run on a Dask LocalCluster of N worker processes.")] = None,
    serial: Annotated[bool, typer.Option("--serial", help="Run in this process (debugging, reference runs).")] = False,
    out: Annotated[Path | None, typer.Option("--out", "-o",
                                             help="Results CSV (default: <study name>.csv); resumed if it exists.")] = None,
    plot: Annotated[Path | None, typer.Option("--plot",
                                              help="Save a plot of a figure vs the first one or two parameters.")] = None,
    figure: Annotated[str | None, typer.Option("--figure", help="Figure to plot (default: the study's first).")] = None,
    cold: Annotated[bool, typer.Option("--cold", help="No warm starts: solve every case from scratch.")] = False,
    retry_failed: Annotated[bool, typer.Option("--retry-failed", help="On resume, run failed cases again.")] = False,
) -> None:
    """Run the cases of STUDY_FILE, one CSV row per case; an interrupted study resumes from its file."""
    import concurrent.futures as cf
    import contextlib
    import logging

    from lawden.errors import InvalidInputError
    from lawden.study import SerialExecutor, dask_executor, load_study, run_study

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    study = load_study(study_file)
    chosen = [n for n, v in (("--workers", workers), ("--scheduler", scheduler),
                             ("--local-cluster", local_cluster), ("--serial", serial or None)) if v is not None]
    if len(chosen) > 1:
        raise InvalidInputError(" / ".join(chosen), "both", "at most one of --workers, --scheduler, --local-cluster, --serial")
    out = out or Path(f"{study.name}.csv")
    with contextlib.ExitStack() as stack:
        if scheduler is not None or local_cluster is not None:
            try:
                executor = stack.enter_context(dask_executor(scheduler=scheduler, local_cluster=local_cluster))
            except ImportError as exc:
                typer.echo(f"error: {exc}", err=True)
                raise typer.Exit(2) from None
        elif serial:
            executor = SerialExecutor()
        else:
            executor = stack.enter_context(cf.ProcessPoolExecutor(max_workers=workers))
        on_row = None
        if sys.stdout.isatty():  # a progress bar only on a terminal
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            progress = stack.enter_context(Progress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                TextColumn("failed {task.fields[failed]}"), TimeRemainingColumn()))
            task = progress.add_task(study.name, total=study.n_cases, failed=0)
            from lawden.study.results_file import finished_cases
            from lawden.study.sampling import cases as _cases

            if out.exists():
                progress.update(task, completed=len(finished_cases(out, study, _cases(study), retry_failed)))
            failed = [0]

            def on_row(row: dict) -> None:
                failed[0] += 0 if row["success"] else 1
                progress.update(task, advance=1, failed=failed[0])

        res = run_study(study, out, executor, warm_start=not cold, retry_failed=retry_failed, on_row=on_row)
    typer.echo(res.summary())
    if plot is not None:
        from lawden.plotting.study import plot_study

        names = [p.name for p in study.parameters]
        plot_study(res.rows, figure or study.figures[0], names[0], names[1] if len(names) > 1 else None, path=plot)
        typer.echo(f"plot: {plot}")
    if not res.success:
        raise typer.Exit(1)


__all__ = ["sweep"]
