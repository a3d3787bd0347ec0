"""Dynamic movement primitives in numpy (filled by the DMP work)."""
