"""``python -m lawden`` runs the command-line interface."""

from lawden.cli import main

main()
