"""The Whitted engine: Blender integration (sync, render engine, properties) and the tracer."""
