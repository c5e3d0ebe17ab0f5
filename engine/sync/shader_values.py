"""Values of shader node inputs: the socket's own value, or a constant node linked to it."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..tracer.errors import SceneError

if TYPE_CHECKING:
    import bpy

CONSTANT_NODES = {"ShaderNodeRGB", "ShaderNodeValue"}
InputValue = float | tuple[float, float, float]  # a scalar, or linear RGB of a colour socket


def linked_node(
    socket: bpy.types.NodeSocket,
) -> tuple[bpy.types.Node | None, bpy.types.NodeSocket | None]:
    """The node feeding ``socket`` through valid, unmuted links and reroutes (or None)."""
    while socket.is_linked:
        link = socket.links[0]
        if link.is_muted or not link.is_valid:
            return None, None
        node = link.from_node
        if node.bl_idname != "NodeReroute":
            return node, link.from_socket
        socket = node.inputs[0]
    return None, None


def input_value(node: bpy.types.Node, name: str, notes: list[str], owner: str) -> InputValue:
    """Value of input ``name`` of ``node``: a float, or an RGB tuple for colour sockets.

    A link from an RGB or Value node gives that node's value; any other link (a texture,
    a math node) is approximated by the socket's own value and noted. Raises SceneError
    for values that are not finite numbers.
    """
    socket = node.inputs[name]
    value = socket.default_value
    source, from_socket = linked_node(socket)
    if source is not None:
        if source.bl_idname in CONSTANT_NODES:
            value = from_socket.default_value
        else:
            notes.append(
                f"{owner}: '{name}' of {node.name} is driven by {source.bl_idname}, "
                f"approximated by the socket's value"
            )
    result: InputValue
    if isinstance(value, float | int | bool):
        result = float(value)
        values = (result,)
    else:
        result = (float(value[0]), float(value[1]), float(value[2]))
        values = result
    if not all(math.isfinite(v) for v in values):
        raise SceneError(f"{owner}: '{name}' of node '{node.name}' is not a finite number")
    return result


def has_input(node: bpy.types.Node, name: str) -> bool:
    return node.inputs.get(name) is not None


def shader_source(socket: bpy.types.NodeSocket) -> bpy.types.Node | None:
    """The shader node whose output feeds ``socket`` (following reroutes), or None."""
    node, _ = linked_node(socket)
    return node
