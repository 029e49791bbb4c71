"""I/O at the edge: case files in, JSON out."""
