"""Object Info per object instance, as Cycles makes it: the random number and the colour
an Object Info node gives (engine.tracer.textures.TextureCoordinates.RANDOM and
OBJECT_COLOR)."""

from __future__ import annotations

import numpy as np

from ..tracer.noise import hash_uint2

UINT32 = 0xFFFFFFFF


def name_hash(name: str) -> int:
    """Cycles' ``hash_string``: i = 37 i + c over the name's UTF-8 bytes, uint32."""
    value = 0
    for byte in name.encode("utf-8"):
        value = (value * 37 + byte) & UINT32
    return value


def object_info(instance) -> tuple[float, float, float, float]:
    """(random number in [0, 1], linear RGB colour) of a depsgraph object instance: the
    random number is an instance's ``random_id``, or for an object itself the hash of its
    name (``hash_uint2(hash_string(name), 0)``), over 2^32 - 1 in float32 as in Cycles."""
    obj = instance.object
    if instance.is_instance:
        random_id = instance.random_id & UINT32
    else:
        random_id = int(hash_uint2(np.uint32(name_hash(obj.name)), np.uint32(0)))
    random = float(np.float32(random_id) * np.float32(1.0 / UINT32))
    r, g, b = (float(c) for c in obj.color[:3])
    return random, r, g, b
