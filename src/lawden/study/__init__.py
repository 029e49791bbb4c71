"""lawden.study."""
