"""Whitted tracer core: plain numpy + embreex, no Blender types."""
