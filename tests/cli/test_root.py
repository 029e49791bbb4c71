"""The CLI root: version, help listing the command groups, one-line case-file errors."""

from __future__ import annotations

import subprocess
import sys

from typer.testing import CliRunner

from lawden import __version__
from lawden.cli import app

runner = CliRunner()


def test_version():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0
    assert res.output.strip() == f"lawden {__version__}"


def test_help_lists_the_three_groups():
    res = runner.invoke(app, ["--help"])
    assert res.exit_code == 0
    for group in ("ascent", "lowthrust", "debris"):
        assert group in res.output


def test_console_script_is_installed():
    out = subprocess.run(
        [sys.executable, "-m", "lawden", "--version"], capture_output=True, text=True, check=True
    )
    assert __version__ in out.stdout


def test_output_folders_are_created(tmp_path):
    """``--json out/x.json`` on a fresh checkout: the CLI creates ``out/`` (README's first command)."""
    from lawden.io.output import prepare_output

    p = prepare_output(tmp_path / "out" / "deeper" / "x.json")
    assert p.parent.is_dir()
    assert prepare_output(None) is None
