"""Errors the tracer raises for input it cannot render."""


class SceneError(ValueError):
    """The scene cannot be rendered as given; the message says why, in one line."""


class RenderAborted(Exception):
    """A tile stopped part-way because the render was cancelled; it has no result."""
