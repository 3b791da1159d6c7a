"""The viser design dashboard (no numerics here: everything is computed in core)."""
