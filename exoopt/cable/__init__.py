"""The cable-driven spherical shoulder rehabilitator of seed 001 (docs/cable-model.md)."""
