"""The results file of a study: one CSV row per case, appended as cases finish.

Columns: ``case, chain, step`` then one column per swept parameter in the
study's units (``thrust [kN]``), ``success, warm, error`` then the figures, then
``wall_s`` (solve time on the worker) and ``worker`` (host:pid or Dask address).

Every row is flushed when written, so a study killed at any moment leaves a file
whose complete rows are valid; an incomplete last line (the kill hit a write) is
dropped on resume.  On resume the file's columns and the inputs of every row are
checked against the study, so a results file is never mixed with another study's.
"""

from __future__ import annotations

import csv
import logging
import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from lawden.errors import CaseFileError
from lawden.study.sampling import Case
from lawden.study.spec import Study

log = logging.getLogger(__name__)

FIXED_HEAD = ("case", "chain", "step")
FIXED_MID = ("success", "warm", "error")
FIXED_TAIL = ("wall_s", "worker")
_INPUT_RTOL = 1e-12


def columns(study: Study) -> list[str]:
    """Column names of ``study``'s results file."""
    return [*FIXED_HEAD, *(p.column for p in study.parameters), *FIXED_MID, *study.figures, *FIXED_TAIL]


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if v != v else repr(v))
    return str(v)


def _parse(v: str) -> Any:
    if v == "":
        return None
    if v in ("true", "false"):
        return v == "true"
    try:
        return int(v)
    except ValueError:
        pass
    try:
        return float(v)
    except ValueError:
        return v


def row_for(study: Study, case: Case, outcome: dict[str, Any]) -> dict[str, Any]:
    """The row of ``case`` (a dict keyed by :func:`columns`) from a worker outcome."""
    row: dict[str, Any] = {"case": case.index, "chain": case.chain, "step": case.step}
    for p in study.parameters:
        row[p.column] = case.inputs[p.name]
    row["success"] = bool(outcome["success"])
    row["warm"] = bool(outcome["warm"])
    row["error"] = outcome.get("error") or ""
    figs = outcome.get("figures", {})
    for f in study.figures:
        v = figs.get(f)
        if hasattr(v, "item"):  # numpy scalar
            v = v.item()
        row[f] = v
    row["wall_s"] = float(outcome["wall_s"])
    row["worker"] = outcome.get("worker", "")
    return row


class ResultsWriter:
    """Appends rows to a results file, one flushed line per case."""

    def __init__(self, path: str | Path, study: Study) -> None:
        self.path = Path(path)
        self.columns = columns(study)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._fh = self.path.open("a", newline="", encoding="utf-8")
        self._w = csv.writer(self._fh)
        if new:
            self._w.writerow(self.columns)
            self._fh.flush()

    def write(self, row: dict[str, Any]) -> None:
        self._w.writerow([_fmt(row.get(c)) for c in self.columns])
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> ResultsWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _drop_partial_last_line(path: Path) -> None:
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        log.warning("%s: dropping an incomplete last line (%d bytes) left by an interrupted run",
                    path, len(data) - cut)
        with path.open("r+b") as fh:
            fh.truncate(cut)


def read_rows(path: str | Path) -> tuple[list[str], list[dict[str, Any]]]:
    """Header and complete rows of a results file (values parsed to bool / int / float / str)."""
    p = Path(path)
    with p.open(newline="", encoding="utf-8") as fh:
        text = fh.read()
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    reader = csv.reader(lines)
    try:
        header = next(reader)
    except StopIteration:
        return [], []
    rows = []
    for ln, rec in enumerate(reader, start=2):
        if len(rec) != len(header):
            raise CaseFileError(str(p), f"line {ln}", rec, f"{len(header)} fields")
        rows.append({h: _parse(v) for h, v in zip(header, rec, strict=True)})
    return header, rows


def load_results(path: str | Path) -> list[dict[str, Any]]:
    """The last row of every case in a results file, sorted by case number."""
    _, rows = read_rows(path)
    last: dict[int, dict[str, Any]] = {}
    for r in rows:
        last[int(r["case"])] = r
    return [last[k] for k in sorted(last)]


def finished_cases(path: str | Path, study: Study, all_cases: Iterable[Case],
                   retry_failed: bool = False) -> set[int]:
    """Case numbers already in the results file of ``study`` (checked to belong to it).

    Raises
    ------
    CaseFileError
        If the file's columns or the inputs of one of its rows differ from ``study``.
    """
    p = Path(path)
    if not p.exists() or p.stat().st_size == 0:
        return set()
    _drop_partial_last_line(p)
    header, _ = read_rows(p)
    expected = columns(study)
    if header != expected:
        raise CaseFileError(str(p), "<header>", header, f"the columns of study {study.name!r}: {expected}")
    by_index = {c.index: c for c in all_cases}
    done = set()
    for r in load_results(p):
        k = int(r["case"])
        c = by_index.get(k)
        if c is None:
            raise CaseFileError(str(p), f"case {k}", k, f"a case number < {len(by_index)} of study {study.name!r}")
        for prm in study.parameters:
            got, want = r[prm.column], c.inputs[prm.name]
            if not isinstance(got, int | float) or not math.isclose(got, want, rel_tol=_INPUT_RTOL, abs_tol=1e-300):
                raise CaseFileError(str(p), f"case {k}.{prm.column}", got,
                                    f"{want!r} (this results file belongs to another study)")
        if r["success"] or not retry_failed:
            done.add(k)
    return done


__all__ = ["columns", "row_for", "ResultsWriter", "read_rows", "load_results", "finished_cases"]
