"""lawden.debris."""
