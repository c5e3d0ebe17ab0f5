"""The Attribute node (Geometry type) reads a mesh's named attribute at hits as Cycles does:
colours, vectors, floats (a grey) and 2D vectors (x, y, 0) on points, corners or faces;
its Factor is the mean of the three components (a 2D vector's is not compared: Cycles
gives its x, Whitted the mean)."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest
from test_textured_materials import _both

SIZE = 48
ATTRIBUTES = {  # name -> (data type, domain, components)
    "height": ("FLOAT", "POINT", 1),
    "direction": ("FLOAT_VECTOR", "CORNER", 3),
    "paint": ("FLOAT_COLOR", "FACE", 4),
    "flat map": ("FLOAT2", "CORNER", 2),
}


def _grid_with_attributes(material):
    grid = bs.add_mesh(
        bpy.context.scene, "grid", material, size=4.0, x_subdivisions=5, y_subdivisions=4
    )
    rng = np.random.default_rng(11)
    for name, (data_type, domain, width) in ATTRIBUTES.items():
        attribute = grid.data.attributes.new(name, data_type, domain)
        values = rng.uniform(0.05, 0.95, (len(attribute.data), width)).astype(np.float32)
        if data_type == "FLOAT_COLOR":
            values[:, 3] = 1.0
        prop = {"FLOAT": "value", "FLOAT_COLOR": "color"}.get(data_type, "vector")
        attribute.data.foreach_set(prop, values.ravel())
    return grid


CASES = [
    (name, output)
    for name in sorted(ATTRIBUTES)
    for output in ("Color", "Factor")
    if (name, output) != ("flat map", "Factor")  # Cycles: its x; Whitted: the mean (noted in docs)
]


@pytest.mark.parametrize("name, output", CASES)
def test_an_attribute_node_reads_the_named_attribute_as_cycles(addon, tmp_path, name, output):
    scene = bs.top_view_scene(SIZE, 4.0)
    material, nodes, links, shader = bs.rough_principled(f"attribute {name}")
    node = nodes.new("ShaderNodeAttribute")
    node.attribute_name = name
    links.new(node.outputs[output], shader.inputs["Base Color"])
    _grid_with_attributes(material)
    whitted, cycles = _both(scene, tmp_path)
    assert cycles.std() > 0.02  # the attribute shows
    difference = np.abs(whitted - cycles)[2:-2, 2:-2]
    assert difference.mean() < 0.01 and np.quantile(difference, 0.99) < 0.06, (
        f"mean {difference.mean():.4f}, 99% {np.quantile(difference, 0.99):.4f}"
    )
