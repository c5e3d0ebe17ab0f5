"""Cryptomatte ids and coverage (engine.tracer.cryptomatte): the specification's hash and
float conversion, ranking, and coverage measured on renders."""

from __future__ import annotations

import dataclasses
import struct

import numpy as np
import pytest
import scenes
from scenes import diffuse, glass, grid_plane, materials, render, settings, two_boxes_and_a_sphere

from engine.tracer.cryptomatte import manifest, murmur3_32, name_hash, name_id, ranked
from engine.tracer.scene import FresnelMode
from engine.tracer.settings import PixelFilter

CRYPTO = ("crypto_object", "crypto_material", "crypto_asset")


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        (b"", 0x00000000),
        (b"hello", 0x248BFA47),
        (b"Hello, world!", 0xC0363E43),
        (b"Cube.Left", 0x78ED7600),  # Cycles 5.3's manifest for an object of that name
        (b"ViewLayer.CryptoObject", 0x542CAFAF),  # the prefix Cycles gives that pass
    ],
)
def test_the_hash_is_murmurhash3_x86_32_with_seed_0(data, expected):
    assert murmur3_32(data) == expected


def test_ids_are_the_hash_as_a_float_with_a_clamped_exponent():
    """Never a NaN, an infinity, zero or a denormal; mantissa and sign kept."""
    names = [f"object.{i:03d}" for i in range(2000)]
    for name in names:
        h = name_hash(name)
        bits = struct.unpack("<I", struct.pack("<f", name_id(name)))[0]
        assert bits & 0x807FFFFF == h & 0x807FFFFF
        assert 1 <= (bits >> 23) & 0xFF <= 254
        assert np.isfinite(name_id(name)) and abs(name_id(name)) >= np.finfo(np.float32).tiny
    assert manifest(["Cube", "Cube", "Cone"]) == {
        "Cube": f"{name_hash('Cube'):08x}",
        "Cone": f"{name_hash('Cone'):08x}",
    }


def test_ranking_adds_each_ids_hits_and_orders_them_by_coverage_then_id():
    a, b, c = name_id("a"), name_id("b"), name_id("c")
    pixel = np.array([0, 0, 0, 0, 1, 1, 1])
    ids = np.array([a, b, a, c, c, b, a], np.float32)
    weight = np.array([0.5, 1.0, 0.5, 0.5, 1.0, 1.0, 1.0])
    out = ranked(pixel, ids, weight, np.array([4.0, 4.0]), levels=2)
    assert out.shape == (2, 4)
    # pixel 0: a 1.0 and b 1.0 tie (the smaller id's bits first), c 0.5 dropped (2 levels)
    first, second = sorted([a, b], key=lambda v: np.float32(v).view(np.uint32))
    np.testing.assert_array_equal(out[0], np.array([first, 0.25, second, 0.25], np.float32))
    tied = sorted([a, b, c], key=lambda v: np.float32(v).view(np.uint32))
    assert out[1][0] == tied[0] and out[1][2] == tied[1]
    np.testing.assert_allclose(out[1][[1, 3]], 0.25)


def boxes_scene():
    """The boxes of the passes tests, with names: objects Left and Right (Right's asset
    is Group), materials floor, red and blue."""
    sc = two_boxes_and_a_sphere()
    sc.meshes[0].instance_crypto = np.array([[name_id("Floor"), name_id("Floor")]])
    sc.meshes[1].instance_crypto = np.array([[name_id("Left"), name_id("Left")]])
    sc.meshes[2].instance_crypto = np.array([[name_id("Right"), name_id("Group")]])
    sc.spheres.crypto = np.array([[name_id("Ball"), name_id("Group")]])
    sc.materials.crypto = np.array([name_id(n) for n in ("floor", "red", "blue")], np.float32)
    return sc


def crypto_settings(**kw):
    return settings(
        32, 32, samples=16, pixel_filter=PixelFilter.BLACKMAN_HARRIS, passes=CRYPTO, **kw
    )


def test_every_pixel_seen_whole_is_covered_once_and_edges_share_it():
    img, _ = render(boxes_scene(), crypto_settings())
    for name in CRYPTO:
        pairs = img.aovs[name]
        assert pairs.shape == (32, 32, 12)
        np.testing.assert_allclose(pairs[..., 1::2].sum(axis=-1), 1.0, rtol=1e-6)
    objects = img.aovs["crypto_object"]
    x, y = scenes.ortho_pixel_offsets(32, 32, 8.0)
    inside_left = (np.abs(x + 2.0) < 0.7) & (np.abs(y) < 0.7)
    assert (objects[inside_left, 0] == np.float32(name_id("Left"))).all()
    assert (objects[inside_left, 1] == 1.0).all()
    edge = (np.abs(x + 1.0) < 0.1) & (np.abs(y) < 0.7)  # the left box's right side
    assert (objects[edge, 3] > 0.0).all()  # a second id shares the pixel
    assets = img.aovs["crypto_asset"]
    on_ball = np.hypot(x, y - 2.5) < 0.7
    assert (assets[on_ball, 0] == np.float32(name_id("Group"))).all()
    assert (img.aovs["crypto_material"][inside_left, 0] == np.float32(name_id("red"))).all()


def test_a_half_clear_card_shares_its_pixels_with_what_lies_behind():
    sc = boxes_scene()
    card_row = {**glass(1.0, FresnelMode.CONSTANT, alpha=0.5), "kd": (0.5, 0.5, 0.5)}
    sc.materials = materials(diffuse(), diffuse(), diffuse(), card_row)
    sc.materials.crypto = np.array([name_id(n) for n in ("floor", "red", "blue", "card")])
    card = grid_plane(-9, -9, 9, 9, z=5.0, material=3)
    card.instance_crypto = np.array([[name_id("Card"), name_id("Card")]])
    sc.meshes.append(card)
    img, _ = render(sc, dataclasses.replace(crypto_settings(), samples=1))
    objects = img.aovs["crypto_object"]
    x, y = scenes.ortho_pixel_offsets(32, 32, 8.0)
    inside_left = (np.abs(x + 2.0) < 0.7) & (np.abs(y) < 0.7)
    found = {objects[inside_left, 0][0], objects[inside_left, 2][0]}
    assert found == {np.float32(name_id("Card")), np.float32(name_id("Left"))}
    np.testing.assert_allclose(objects[inside_left][:, [1, 3]], 0.5)


def test_cryptomatte_casts_no_rays_and_is_the_same_for_any_tiling():
    st = crypto_settings()
    plain, r_plain = render(boxes_scene(), dataclasses.replace(st, passes=()))
    full, r_full = render(boxes_scene(), st)
    tiled, _ = render(boxes_scene(), dataclasses.replace(st, tile_size=7, threads=2))
    assert r_plain.stats.rays == r_full.stats.rays
    np.testing.assert_array_equal(plain.rgba, full.rgba)
    for name in CRYPTO:
        np.testing.assert_array_equal(full.aovs[name], tiled.aovs[name])


def test_adaptive_sampling_keeps_coverage_a_share_of_each_pixels_own_samples():
    img, r = render(boxes_scene(), crypto_settings(adaptive_threshold=0.01))
    assert r.stats.rays["camera"] < 32 * 32 * 16
    np.testing.assert_allclose(img.aovs["crypto_object"][..., 1::2].sum(axis=-1), 1.0, rtol=1e-6)


def test_levels_set_how_many_ids_each_pixel_keeps():
    img, _ = render(boxes_scene(), crypto_settings(crypto_levels=2))
    assert img.aovs["crypto_object"].shape == (32, 32, 4)
