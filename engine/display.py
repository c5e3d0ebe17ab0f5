"""The viewport's image on screen: one GPU texture per new image, drawn over the region.

Called from ``RenderEngine.view_draw`` between ``bind_display_space_shader`` and
``unbind_display_space_shader``: the pixels stay scene linear and Blender's view
transform applies, as for Cycles' viewport.
"""

from __future__ import annotations

import gpu
import numpy as np
from gpu_extras.presets import draw_texture_2d

from .tracer.progressive import Snapshot


class Display:
    """The texture of the last image drawn; a snapshot is uploaded once."""

    def __init__(self) -> None:
        self._version = -1
        self._texture: gpu.types.GPUTexture | None = None

    def draw(self, snapshot: Snapshot, width: int, height: int) -> None:
        """Draw ``snapshot`` (it must hold an image) stretched over ``width`` x ``height``
        region pixels, premultiplied alpha over what is below."""
        if snapshot.version != self._version:
            rgba = np.ascontiguousarray(snapshot.rgba, np.float32)
            rows, cols = rgba.shape[:2]
            pixels = gpu.types.Buffer("FLOAT", rgba.size, rgba.reshape(-1))
            self._texture = gpu.types.GPUTexture((cols, rows), format="RGBA32F", data=pixels)
            self._version = snapshot.version
        gpu.state.blend_set("ALPHA_PREMULT")
        draw_texture_2d(self._texture, (0, 0), width, height)
        gpu.state.blend_set("NONE")
