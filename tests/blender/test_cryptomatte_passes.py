"""Cryptomatte through Blender against Cycles 5.3: the same ids per pixel, the coverage,
and the manifests Blender's compositor reads from the EXR header."""

from __future__ import annotations

import importlib
import json

import blender_support as bs
import numpy as np
import pytest

KINDS = ("Object", "Material", "Asset")


def named_scene(engine: str):
    """Two named cubes with materials Red and Blue, a child (no material) parented to the
    right one, the left one instanced from a collection; every Cryptomatte pass on."""
    scene = bs.new_scene(engine, (64, 32))
    if engine == "CYCLES":
        bs.use_cycles(scene, 16)
    bs.add_camera(scene, location=(0, 0, 10), type="ORTHO", ortho_scale=8.0)
    left = bs.add_mesh(scene, "cube", bs.principled("Red"), size=2.0, location=(-2, 0, 0))
    right = bs.add_mesh(scene, "cube", bs.principled("Blue"), size=2.0, location=(2, 0, 0))
    child = bs.add_mesh(scene, "cube", size=0.5, location=(0, 0, 1.2))
    left.name, right.name, child.name = "Cube.Left", "Cube.Right", "Child"
    child.parent = right
    bs.instance_collection(scene, left, [(0.0, 2.5, 0.0)])
    layer = scene.view_layers[0]
    for kind in KINDS:
        setattr(layer, f"use_pass_cryptomatte_{kind.lower()}", True)
    return scene


def exr_manifests(path) -> dict[str, dict[str, str]]:
    """Pass name -> manifest, from the ``cryptomatte/<key>/...`` header attributes."""
    attributes = bs.exr_attributes(path)
    return {
        value.decode(): json.loads(attributes[key.replace("/name", "/manifest")])
        for key, value in attributes.items()
        if key.startswith("cryptomatte/") and key.endswith("/name")
    }


@pytest.fixture(scope="module")
def rendered(addon, tmp_path_factory):
    folder = tmp_path_factory.mktemp("crypto")
    return {
        engine: (
            bs.render_passes(named_scene(engine), folder / f"{engine}.exr"),
            folder / f"{engine}.exr",
        )
        for engine in ("CYCLES", "WHITTED")
    }


@pytest.mark.parametrize("kind", KINDS)
def test_cryptomatte_ids_match_cycles_and_coverage_away_from_outlines(rendered, kind):
    ours, theirs = rendered["WHITTED"][0], rendered["CYCLES"][0]
    for level in range(3):
        for channel in "rgba":
            assert f"ViewLayer.Crypto{kind}{level:02d}.{channel}" in ours
    rank0 = f"ViewLayer.Crypto{kind}00"
    first_id = theirs[f"{rank0}.r"]
    outlines = bs.edge_pixels(first_id.view(np.uint32).astype(np.int64) % 7919 + 1)
    whole = ~(outlines | bs.edge_pixels(outlines))  # 2 px in: the filters reach 1.5 px
    np.testing.assert_array_equal(ours[f"{rank0}.r"][whole], first_id[whole])
    np.testing.assert_allclose(ours[f"{rank0}.g"][whole], theirs[f"{rank0}.g"][whole], atol=1e-6)
    assert len(set(ours[f"{rank0}.r"][whole].tolist())) >= 3  # the scene's names, and none
    coverage = sum(ours[f"ViewLayer.Crypto{kind}{i // 2:02d}.{'ga'[i % 2]}"] for i in range(6))
    seen = ours["ViewLayer.CryptoObject00.r"] != 0.0
    np.testing.assert_allclose(coverage[seen & whole], 1.0, rtol=1e-6)


def test_the_manifests_name_what_cycles_names(rendered):
    ours, theirs = exr_manifests(rendered["WHITTED"][1]), exr_manifests(rendered["CYCLES"][1])
    assert set(ours) == {f"ViewLayer.Crypto{kind}" for kind in KINDS}
    for name, found in ours.items():
        assert found, name
        for item, value in found.items():
            assert theirs[name][item] == value, (name, item)
    assert set(ours["ViewLayer.CryptoObject"]) == {"Cube.Left", "Cube.Right", "Child"}
    assert set(ours["ViewLayer.CryptoMaterial"]) == {"Red", "Blue", "default_surface"}


def test_levels_set_the_number_of_cryptomatte_passes(addon, tmp_path):
    scene = named_scene("WHITTED")
    scene.view_layers[0].pass_cryptomatte_depth = 3  # rounded up to two pairs per RGBA
    channels = bs.render_passes(scene, tmp_path / "levels.exr")
    assert "ViewLayer.CryptoObject01.r" in channels
    assert "ViewLayer.CryptoObject02.r" not in channels


def test_the_compositors_cryptomatte_node_picks_a_matte_by_name(addon, tmp_path):
    """End to end: Blender's Cryptomatte node reads Whitted's passes and manifest, and its
    matte of Cube.Right covers that cube but not its child."""
    import bpy

    scene = named_scene("WHITTED")
    tree = bpy.data.node_groups.new("compositor", "CompositorNodeTree")
    scene.compositing_node_group = tree
    matte = tree.nodes.new("CompositorNodeCryptomatteV2")
    matte.source, matte.scene, matte.matte_id = "RENDER", scene, "Cube.Right"
    tree.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    tree.links.new(matte.outputs["Matte"], tree.nodes.new("NodeGroupOutput").inputs[0])
    scene.render.use_compositing = True
    picked = bs.render(scene, tmp_path / "matte.exr")["rgba"][..., 0]
    first = bs.render_passes(named_scene("WHITTED"), tmp_path / "ids.exr")[
        "ViewLayer.CryptoObject00.r"
    ]
    name_id = importlib.import_module(addon.__name__ + ".engine.tracer.cryptomatte").name_id
    outlines = bs.edge_pixels(first.view(np.uint32).astype(np.int64) % 7919 + 1)
    whole = ~(outlines | bs.edge_pixels(outlines))
    cube = first == np.float32(name_id("Cube.Right"))
    assert (cube & whole).sum() > 20 and ((~cube) & whole).sum() > 20
    np.testing.assert_allclose(picked[cube & whole], 1.0, atol=1e-5)
    np.testing.assert_allclose(picked[~cube & whole], 0.0, atol=1e-5)
