"""Output files at the edge: the CLI writes JSON, CSV and PNG where the user asks."""

from __future__ import annotations

from pathlib import Path


def prepare_output(path: Path | str | None) -> Path | None:
    """Create the parent folders of an output file and return it as a :class:`~pathlib.Path`.

    ``None`` passes through, so a CLI can call it on every optional ``--json``/``--plot``/``--out``.
    """
    if path is None:
        return None
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    return p


__all__ = ["prepare_output"]
