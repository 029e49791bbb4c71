"""``lawden debris``: command group (filled by its application)."""

from __future__ import annotations

import typer

app = typer.Typer(no_args_is_help=True)
