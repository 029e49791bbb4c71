"""lawden.ascent."""
