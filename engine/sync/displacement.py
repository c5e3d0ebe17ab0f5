"""A material's displacement (Material Output > Displacement) as Cycles renders it.

Bump Only, Cycles' default method, turns the displacement into a bump of the shading
normal that every shader of the material starts from: a Bump node of strength 1 and
distance 1 on the height dot(D, N), where a Displacement node's D is
(Height - Midlevel) x Scale along the normal (in object space: through the object's
matrix). The midlevel shifts all three bump samples alike, so the bump is the Height's,
at distance Scale. Displacement Only moves the mesh's vertices by D (engine.tracer.displace),
Displacement and Bump both moves them and bends the normal.
"""

from __future__ import annotations

from typing import NamedTuple

from ..tracer.scene import DisplacementMethod
from .shader_values import active_output, socket_value, upstream
from .textures import ImageCache, TextureContext, TextureRef, mask_texture

# a row's displacement columns (engine.tracer.scene.Materials), in DisplacementRef's order
DISPLACEMENT_COLUMNS = (
    "displacement_texture",
    "displacement_scale",
    "displacement_midlevel",
    "displacement_object",
    "displacement_method",
)
METHODS = {  # Material > Settings > Displacement
    "BUMP": DisplacementMethod.BUMP,
    "DISPLACEMENT": DisplacementMethod.TRUE,
    "BOTH": DisplacementMethod.BOTH,
}


class DisplacementRef(NamedTuple):
    """A Displacement node's height texture, its scale (metres per unit of height) and
    midlevel, whether that scale is in object space, and the material's method."""

    texture: TextureRef
    scale: float
    midlevel: float
    object_space: bool
    method: DisplacementMethod


def material_displacement(material, notes: list[str], images: ImageCache) -> DisplacementRef | None:
    """The displacement of ``material``'s active output, or None (none, or flat)."""
    output = active_output(material)
    if output is None or output.inputs.get("Displacement") is None:
        return None
    up = upstream(output.inputs["Displacement"])
    node, owner = up.node, f"material '{material.name}'"
    if node is None:
        return None
    if node.bl_idname != "ShaderNodeDisplacement" or node.mute:
        notes.append(f"{owner}: the displacement from {node.name} is not read")
        return None
    normal = node.inputs["Normal"]
    if upstream(normal, up.groups).node is not None:
        notes.append(f"{owner}: the Normal of {node.name} is ignored")
    ctx = TextureContext(notes, owner, images, None, {})
    method = METHODS[material.displacement_method]
    scale = float(socket_value(node.inputs["Scale"], notes, owner, up.groups))
    midlevel = float(socket_value(node.inputs["Midlevel"], notes, owner, up.groups))
    height = mask_texture(node, "Height", ctx, up.groups)
    if height is None:  # one height everywhere: no bump, but Cycles moves every vertex
        noted = len(notes)
        value = float(socket_value(node.inputs["Height"], notes, owner, up.groups))
        constant = len(notes) == noted  # else a node not read, noted as such
        if constant and method != DisplacementMethod.BUMP and (value - midlevel) * scale != 0.0:
            notes.append(
                f"{owner}: the constant Height of {node.name} would move every vertex by "
                f"{(value - midlevel) * scale:g} along its normal; the mesh is left as it is"
            )
        return None
    if scale == 0.0:
        return None
    return DisplacementRef(height, scale, midlevel, node.space == "OBJECT", method)


def displacement_row(displacement: DisplacementRef | None) -> dict:
    """The materials-table columns of a displacement (engine.tracer.scene.Materials)."""
    if displacement is None:
        return {}
    values = (
        displacement.texture,
        displacement.scale,
        displacement.midlevel,
        displacement.object_space,
        int(displacement.method),
    )
    return dict(zip(DISPLACEMENT_COLUMNS, values, strict=True))
