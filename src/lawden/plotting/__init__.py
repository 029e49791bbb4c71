"""lawden.plotting."""
