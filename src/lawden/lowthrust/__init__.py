"""lawden.lowthrust."""
