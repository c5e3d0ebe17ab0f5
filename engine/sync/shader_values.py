"""Values of shader node inputs: the socket's own value, or a constant node linked to it.

Links are followed through reroutes and node groups: a group node's output leads to the
socket of its Group Output inside, and a Group Input there back out to the group node's
input. A node inside groups is named with the group nodes around it (``Groups``, outermost
first), because one group can be used several times with different inputs.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..tracer.color_nodes import LUMINANCE
from ..tracer.errors import SceneError
from ..tracer.textures import ColorOp, constant_color, is_vector
from .node_specs import COLOR_NODES, reads_output

if TYPE_CHECKING:
    import bpy

CONSTANT_NODES = {"ShaderNodeRGB", "ShaderNodeValue"}
MAX_GROUP_NESTING = 32  # groups deeper than this are not entered (Blender forbids cycles)
MAX_FOLDED_NODES = 32  # deeper graphs of constant colour nodes are not folded
InputValue = float | tuple[float, float, float]  # a scalar, or linear RGB of a colour socket
Groups = tuple  # the group nodes (bpy.types.ShaderNodeGroup) around a node, outermost first


@dataclass(frozen=True)
class Upstream:
    """What feeds an input socket, through reroutes and node groups."""

    node: bpy.types.Node | None  # the node whose output feeds it; None: no node does
    output: bpy.types.NodeSocket | None  # that node's output socket
    groups: Groups  # the group nodes around ``node`` (or around ``socket``)
    socket: bpy.types.NodeSocket  # the input reached last: its own value counts if no node


def active_output(owner, uses_nodes: bool = True):
    """The output node Cycles renders of a material's or a light's node tree, or None when
    it has no tree in use (``uses_nodes``: what a data-block without the ``use_nodes``
    flag does)."""
    with warnings.catch_warnings():  # use_nodes is deprecated in 5.x, meaningful in 4.x
        warnings.simplefilter("ignore", DeprecationWarning)
        in_use = bool(getattr(owner, "use_nodes", uses_nodes))
    tree = owner.node_tree if in_use else None
    return tree.get_output_node("CYCLES") if tree is not None else None


def upstream(socket: bpy.types.NodeSocket, groups: Groups = ()) -> Upstream:
    """The node feeding ``socket`` (which sits inside ``groups``) through valid, unmuted links,
    reroutes, group nodes and Group Inputs."""
    while True:
        if not socket.is_linked:
            return Upstream(None, None, groups, socket)
        link = socket.links[0]
        if link.is_muted or not link.is_valid:
            return Upstream(None, None, groups, socket)
        node, output = link.from_node, link.from_socket
        if node.bl_idname == "NodeReroute":
            socket = node.inputs[0]
            continue
        if node.bl_idname == "NodeGroupInput":
            outer = _by_identifier(groups[-1].inputs, output.identifier) if groups else None
            if outer is None:  # a Group Input outside any group feeds nothing
                return Upstream(None, None, groups, socket)
            socket, groups = outer, groups[:-1]
            continue
        if node.bl_idname == "ShaderNodeGroup" and not node.mute:
            inner = _group_output_socket(node, output.identifier)
            if inner is None or len(groups) >= MAX_GROUP_NESTING:
                return Upstream(None, None, groups, socket)
            socket, groups = inner, (*groups, node)
            continue
        return Upstream(node, output, groups, socket)


def _by_identifier(sockets, identifier: str):
    return next((s for s in sockets if s.identifier == identifier), None)


def _group_output_socket(group: bpy.types.Node, identifier: str):
    """The input of the group's active Group Output that its output ``identifier`` shows."""
    tree = group.node_tree
    if tree is None:
        return None
    outputs = [n for n in tree.nodes if n.bl_idname == "NodeGroupOutput"]
    active = next((n for n in outputs if n.is_active_output), outputs[0] if outputs else None)
    return None if active is None else _by_identifier(active.inputs, identifier)


def reached_outputs(socket: bpy.types.NodeSocket, groups: Groups = ()) -> frozenset:
    """The node outputs whose values reach ``socket`` (through groups, reroutes and muted
    nodes' pass-throughs), as (group_key of the node, output identifier): what Cycles keeps
    of a node tree once it drops the nodes nothing uses."""
    seen: set[tuple] = set()
    stack = [(socket, groups)]
    while stack:
        source = upstream(*stack.pop())
        if source.node is None:
            continue
        key = (group_key(source.node, source.groups), source.output.identifier)
        if key in seen:
            continue
        seen.add(key)
        node = source.node
        inputs = (
            [link.from_socket for link in node.internal_links if link.to_socket == source.output]
            if node.mute
            else list(node.inputs)
        )
        stack += [(inp, source.groups) for inp in inputs]
    return frozenset(seen)


def group_key(node: bpy.types.Node, groups: Groups) -> tuple[int, ...]:
    """A key telling a node apart from the same node reached through other group nodes."""
    return (node.as_pointer(), *(group.as_pointer() for group in groups))


def input_value(
    node: bpy.types.Node, name: str, notes: list[str], owner: str, groups: Groups = ()
) -> InputValue:
    """Value of input ``name`` of ``node`` (inside ``groups``): see :func:`socket_value`."""
    return socket_value(node.inputs[name], notes, owner, groups)


def socket_value(
    socket: bpy.types.NodeSocket, notes: list[str], owner: str, groups: Groups = ()
) -> InputValue:
    """Value of an input socket (inside ``groups``): a float, or an RGB tuple for colour and
    vector sockets.

    A link from an RGB or Value node gives that node's value, through groups the value of
    the group socket it comes from; a colour or value node fed only by such constants
    (node_specs.COLOR_NODES: Mix, Math, ...) gives what it computes from them. Any other link
    (a texture) is approximated by the value of the socket it arrives at, and noted. Raises
    SceneError for values that are not finite numbers.
    """
    node, name = socket.node, socket.name
    source = upstream(socket, groups)
    value = source.socket.default_value
    if source.node is not None:
        folded = None
        if source.node.bl_idname in COLOR_NODES:
            folded = _folded(source, notes, owner)
        if source.node.bl_idname in CONSTANT_NODES:
            value = source.output.default_value
        elif folded is not None:
            value = folded
        else:
            notes.append(
                f"{owner}: '{name}' of {node.name} is driven by {source.node.bl_idname}, "
                f"approximated by the socket's value"
            )
    result = _as_socket_type(value, socket)
    values = result if isinstance(result, tuple) else (result,)
    if not all(math.isfinite(v) for v in values):
        raise SceneError(f"{owner}: '{name}' of node '{node.name}' is not a finite number")
    return result


def _folded(source: Upstream, notes: list[str], owner: str) -> InputValue | None:
    """What a colour or value node's output (``source``) computes when only constants feed
    it (unlinked sockets, RGB and Value nodes, other such nodes): a float for a value, an
    RGBA tuple for a colour, an XYZ tuple for a vector; None when anything else feeds it
    (or a node on the way is muted). A result that is not a finite number is 0, as at hits."""
    value = _fold(source, notes, owner, {}, 0)
    if value is None or not isinstance(value, tuple):
        return value if value is None or math.isfinite(value) else 0.0
    rgb = value[:3] if all(math.isfinite(v) for v in value[:3]) else (0.0, 0.0, 0.0)
    return (*rgb, *value[3:])


def _fold(source: Upstream, notes: list[str], owner: str, done: dict, depth: int):
    """:func:`_folded` before the finite check, each node folded once (``done``)."""
    node = source.node
    key = (*group_key(node, source.groups), source.output.identifier)
    if key in done:
        return done[key]
    done[key] = None
    if node.mute or depth >= MAX_FOLDED_NODES or not reads_output(node, source.output):
        return None
    spec = COLOR_NODES[node.bl_idname](node, source.output, notes, owner)
    if spec is None:
        return None
    inputs = []
    for index, socket in enumerate(spec.sockets):
        if not hasattr(socket, "default_value"):  # what a hit gives (the view): no constant
            return None
        up = upstream(socket, source.groups)
        value = up.socket.default_value
        if up.node is not None and up.node.bl_idname in CONSTANT_NODES:
            value = up.output.default_value
        elif up.node is not None:
            if up.node.bl_idname not in COLOR_NODES:
                return None
            value = _fold(up, notes, owner, done, depth + 1)
            if value is None:
                return None
        elif spec.defaults and index in spec.defaults:
            return None  # an unlinked Normal reads the hit's
        inputs.append(_as_socket_type(value, socket))
    op = ColorOp(spec.kind, tuple(inputs), spec.params, spec.blend, spec.table, node.name)
    color = constant_color(op)
    if op.value_output:
        done[key] = float(color[0])
    elif is_vector(op):
        done[key] = tuple(float(c) for c in color)
    else:
        done[key] = (*(float(c) for c in color), 1.0)
    return done[key]


def _as_socket_type(value, socket: bpy.types.NodeSocket) -> InputValue:
    """``value`` converted as Blender converts between the sockets of a link: a scalar into
    a colour or vector gives it in every channel; a colour into a scalar its luminance, a
    vector the mean of its components."""
    scalar = isinstance(value, float | int | bool)
    wants_scalar = isinstance(socket.default_value, float | int | bool)
    if scalar:
        v = float(value)
        return v if wants_scalar else (v, v, v)
    rgb = (float(value[0]), float(value[1]), float(value[2]))
    if not wants_scalar:
        return rgb
    if len(value) == 4:  # a colour socket (RGBA)
        return float(sum(w * c for w, c in zip(LUMINANCE, rgb, strict=True)))
    return sum(rgb) / 3.0


def has_input(node: bpy.types.Node, name: str) -> bool:
    return node.inputs.get(name) is not None
