"""lawden.pmp."""
