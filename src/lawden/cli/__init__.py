"""Command-line interface (typer + rich), the outermost edge of lawden.

Each command group lives in its own module and imports the heavy parts of
lawden (heyoka, HiGHS, matplotlib) only inside its commands, so that
``lawden --help`` stays fast.
"""

from __future__ import annotations

import typer

from lawden import __version__
from lawden.cli import ascent as _ascent
from lawden.cli import debris as _debris
from lawden.cli import lowthrust as _lowthrust
from lawden.cli.sweep import sweep as _sweep
from lawden.errors import LawdenError

app = typer.Typer(
    name="lawden",
    help="Optimal space trajectories by Pontryagin's principle.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.add_typer(_ascent.app, name="ascent", help="Launcher upper stage: minimum-propellant flight to orbit.")
app.add_typer(_lowthrust.app, name="lowthrust", help="Low-thrust transfers, unified element-based formulation.")
app.add_typer(_debris.app, name="debris", help="Multiple space debris collecting mission planner.")
app.command("sweep", help="Parameter study: one CSV row per case, resumable; process pool or Dask.")(_sweep)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"lawden {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version_callback, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Optimal space trajectories by Pontryagin's principle."""


def main() -> None:
    """Entry point of the ``lawden`` script: invalid input ends in a one-line error, exit code 2."""
    try:
        app()
    except LawdenError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise SystemExit(2) from None


__all__ = ["app", "main"]
