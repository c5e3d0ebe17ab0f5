"""Hair renders as Cycles renders it (engine.sync.hair, engine.tracer.strands): Curves
objects and particle hair become tubes around their strands, which cover the image as
Cycles' round curves do and shade alike; Hair Info reads the strands; the hair shaders
take the hair's colour."""

from __future__ import annotations

import blender_support as bs
import bpy
import numpy as np
import pytest

FRINGE_POINTS = 5


def _fringe(scene, material, strands: int = 40, radius: float | None = 0.02, poly=False):
    """A Curves object: ``strands`` wavy vertical strands of 5 points in the xz plane, from
    z = -1 to 1 across x in [-1.5, 1.5]."""
    curves = bpy.data.hair_curves.new("fringe")
    curves.add_curves([FRINGE_POINTS] * strands)
    k = np.arange(FRINGE_POINTS)
    x = np.linspace(-1.5, 1.5, strands)[:, None] + 0.1 * np.sin(k)[None, :]
    z = np.broadcast_to(-1.0 + 0.5 * k, x.shape)
    points = np.stack([x, np.zeros_like(x), z], axis=-1).astype(np.float32)
    curves.attributes["position"].data.foreach_set("vector", points.ravel())
    if radius is not None:
        radii = curves.attributes.new("radius", "FLOAT", "POINT")
        radii.data.foreach_set(
            "value", np.full(points.shape[0] * FRINGE_POINTS, radius, np.float32)
        )
    if poly:
        curves.set_types(type="POLY")
    if material is not None:
        curves.materials.append(material)
    obj = bpy.data.objects.new("fringe", curves)
    scene.collection.objects.link(obj)
    return obj


def _front_view(engine: str, size: int = 96):
    """A scene seen from -y, lit by a sun from the front and above (45 degrees), on a
    transparent film."""
    scene = bs.engine_scene(engine, (size, size), cycles_samples=64, whitted_samples=16)
    bs.add_camera(scene, location=(0, -6, 0), rotation=(np.pi / 2, 0, 0))
    bs.add_light(scene, "SUN", (0, -5, 5), rotation=(np.pi / 4, 0, 0), energy=3.0, angle=0.0)
    scene.render.film_transparent = True
    return scene


def _grey():
    return bs.principled("grey", Base_Color=(0.8, 0.8, 0.8, 1.0), Roughness=1.0)


def _hair_on_plane(scene, children: str = "NONE"):
    """A 2 m plane with 300 hair particles 1 m long, 4 cm thick at the root, 2 cm at the
    tip (or their interpolated children, 5 each)."""
    plane = bs.add_mesh(scene, "plane", _grey(), size=2.0)
    plane.modifiers.new("hair", "PARTICLE_SYSTEM")
    settings = plane.particle_systems[0].settings
    settings.type, settings.count, settings.hair_length = "HAIR", 300, 1.0
    settings.radius_scale, settings.tip_radius = 0.04, 0.5
    settings.child_type = children
    settings.rendered_child_count = settings.child_percent = 5
    return plane


def _synced(notes=None):
    from whitted.engine.sync import sync_scene

    return sync_scene(bpy.context.evaluated_depsgraph_get(), notes=notes)[0]


def test_a_curves_object_becomes_a_tube_around_each_strand(addon):
    scene = bs.new_scene()
    bs.add_camera(scene)
    scene.whitted.hair_sides, scene.whitted.hair_subdivisions = 5, 3
    _fringe(scene, _grey(), strands=4, radius=None)
    (mesh,) = _synced().meshes
    rings = mesh.vertices.reshape(-1, 5, 3)
    assert 4 * FRINGE_POINTS <= len(rings) <= 4 * ((FRINGE_POINTS - 1) * 3 + 1)
    assert len(mesh.triangles) == (len(rings) - 4) * 5 * 2  # quads between a strand's rings
    spokes = np.linalg.norm(rings - rings.mean(axis=1, keepdims=True), axis=2)
    stretch = (np.pi / 5) / np.sin(np.pi / 5)
    np.testing.assert_allclose(spokes, 0.005 * stretch, rtol=1e-3)  # Cycles' 0.005 m


def test_hair_whose_materials_read_no_hair_info_keeps_none(addon):
    scene = bs.new_scene()
    bs.add_camera(scene)
    _fringe(scene, _grey(), strands=4)
    (mesh,) = _synced().meshes
    assert mesh.corner_hair is None


def test_the_view_layers_hair_filter_leaves_hair_out(addon):
    scene = bs.new_scene()
    bs.add_camera(scene)
    _fringe(scene, _grey(), strands=4)
    _hair_on_plane(scene)
    bpy.context.view_layer.use_strand = False
    assert [m.name for m in _synced().meshes] == ["Plane"]


def test_particle_hair_takes_its_material_slot_and_its_emitter_can_hide(addon):
    scene = bs.new_scene()
    bs.add_camera(scene)
    plane = _hair_on_plane(scene)
    plane.data.materials.append(bs.principled("fur"))
    plane.particle_systems[0].settings.material = 2
    plane.show_instancer_for_render = False
    plane.show_instancer_for_viewport = False  # the test's depsgraph is the viewport's
    synced = _synced()
    (hair,) = synced.meshes
    assert {synced.materials.names[row] for row in hair.material_ids} == {"fur"}
    sides = scene.whitted.hair_sides
    rings = hair.vertices.reshape(-1, sides, 3)
    spokes = np.linalg.norm(rings - rings.mean(axis=1, keepdims=True), axis=2)
    stretch = (np.pi / sides) / np.sin(np.pi / sides)
    # Hair Shape: half the 4 cm root diameter, 0 at the closed tip
    assert spokes.max() == pytest.approx(0.5 * 0.04 * stretch, rel=1e-3)
    assert spokes.min() == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("poly", [False, True])
def test_a_lit_curves_fringe_renders_as_in_cycles(addon, tmp_path, poly):
    """40 strands 4 cm thick under a sun: the covered share of the image within 3 % of
    Cycles' and the light within 8 % (measured with the default 5 sides: 0.5 % and 4.6 %
    less for smooth curves; 3 sides show 10 % less light, 16 sides 0.6 %. Poly curves
    cover 2 % less: Cycles caps their ends with half spheres, Whitted's tubes are open)."""
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = _front_view(engine)
        _fringe(scene, _grey(), poly=poly)
        out.append(bs.render(scene, tmp_path / f"{engine}.exr")["rgba"])
    whitted, cycles = out
    assert whitted[..., 3].mean() == pytest.approx(cycles[..., 3].mean(), rel=0.03)
    assert whitted[..., :3].mean() == pytest.approx(cycles[..., :3].mean(), rel=0.08)
    assert np.abs(whitted[..., 3] - cycles[..., 3]).mean() < 0.05  # the strands in place


@pytest.mark.parametrize("children", ["NONE", "INTERPOLATED"])
def test_particle_hair_renders_as_in_cycles(addon, tmp_path, children):
    """300 tapering hairs on a plane (or 1500 interpolated children): coverage within 2 %
    of Cycles' and the light within 8 % (measured: 0.4 % and 5.9 % less, 0.0 % and 3.2 %)."""
    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = _front_view(engine)
        scene.camera.location, scene.camera.rotation_euler = (0, -6, 1.0), (np.radians(85), 0, 0)
        _hair_on_plane(scene, children)
        out.append(bs.render(scene, tmp_path / f"{engine}.exr")["rgba"])
    whitted, cycles = out
    assert whitted[..., 3].mean() == pytest.approx(cycles[..., 3].mean(), rel=0.02)
    assert whitted[..., :3].mean() == pytest.approx(cycles[..., :3].mean(), rel=0.08)


def _emitting(name: str, link) -> bpy.types.Material:
    """An emission material whose colour comes from ``link(nodes, emission socket)``."""
    material = bpy.data.materials.new(name)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    emission = nodes.new("ShaderNodeEmission")
    links.new(emission.outputs[0], nodes["Material Output"].inputs["Surface"])
    link(nodes, links, emission.inputs["Color"])
    return material


def test_hair_info_intercept_runs_up_the_strands_as_in_cycles(addon, tmp_path):
    """Hair Info's Intercept as an emission's colour: 0 at the roots, 1 at the tips. Row by
    row across the fringe's height the image follows Cycles' within 0.03."""

    def intercept(nodes, links, color):
        links.new(nodes.new("ShaderNodeHairInfo").outputs["Intercept"], color)

    out = []
    for engine in ("WHITTED", "CYCLES"):
        scene = _front_view(engine, size=64)
        _fringe(scene, _emitting("intercept", intercept), radius=0.04)
        rgba = bs.render(scene, tmp_path / f"{engine}.exr")["rgba"]
        covered = rgba[..., 3].sum(axis=1)
        out.append(np.where(covered > 1.0, rgba[..., 0].sum(axis=1) / np.maximum(covered, 1), 0))
    whitted, cycles = out
    rows = (cycles > 0) & (whitted > 0)
    assert rows.sum() > 20
    np.testing.assert_allclose(whitted[rows], cycles[rows], atol=0.03)
    assert whitted[rows][-1] > 0.9 and whitted[rows][0] < 0.1  # top rows are the tips


def test_hair_info_random_differs_per_strand_and_is_zero_off_hair(addon):
    """Hair Info read by the material: Random differs per strand, in [0, 1); Is Strand is
    1 on the tubes; both 0 on a mesh. Hair whose materials read no Hair Info keeps none."""
    from whitted.engine.tracer.texcoords import corner_coordinates
    from whitted.engine.tracer.textures import TextureCoordinates

    def random(nodes, links, color):
        links.new(nodes.new("ShaderNodeHairInfo").outputs["Random"], color)

    scene = bs.new_scene()
    bs.add_camera(scene)
    material = _emitting("random", random)
    _fringe(scene, material, strands=6)
    bs.add_mesh(scene, "cube", material, location=(0, 5, 0))
    meshes = {m.name: m for m in _synced().meshes}
    hair, cube = meshes["fringe"], meshes["Cube"]
    every = np.ones(len(hair.triangles), bool)
    random = corner_coordinates(hair, TextureCoordinates.HAIR_RANDOM, hair.triangles, every)
    per_strand = np.unique(random[..., 0].round(6))
    assert len(per_strand) == 6 and (per_strand >= 0).all() and (per_strand < 1).all()
    strand = corner_coordinates(hair, TextureCoordinates.HAIR_IS_STRAND, hair.triangles, every)
    assert (strand == 1.0).all()
    assert hair.corner_hair is not None and cube.corner_hair is None
    on_cube = np.ones(len(cube.triangles), bool)
    for kind in (TextureCoordinates.HAIR_RANDOM, TextureCoordinates.HAIR_IS_STRAND):
        assert not corner_coordinates(cube, kind, cube.triangles, on_cube).any()


def _hair_shader(parametrization: str, **inputs) -> bpy.types.Material:
    material = bpy.data.materials.new(parametrization.lower())
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.remove(nodes["Principled BSDF"])
    hair = nodes.new("ShaderNodeBsdfHairPrincipled")
    hair.parametrization = parametrization
    for name, value in inputs.items():
        hair.inputs[name.replace("_", " ")].default_value = value
    links.new(hair.outputs[0], nodes["Material Output"].inputs["Surface"])
    return material


def test_principled_hair_shades_in_the_colour_cycles_derives(addon):
    """Direct Coloring keeps its Color; Melanin gives the colour whose absorption Cycles
    derives from the pigments (darker with more melanin, redder with more redness)."""
    from whitted.engine.tracer.hair_color import hair_absorption, hair_color

    scene = bs.new_scene()
    bs.add_camera(scene)
    direct = _hair_shader("COLOR", Color=(0.6, 0.3, 0.1, 1.0))
    melanin = _hair_shader("MELANIN", Melanin=0.6, Melanin_Redness=0.4)
    for index, material in enumerate((direct, melanin)):
        _fringe(scene, material, strands=2).location.y = index
    notes: list[str] = []
    synced = _synced(notes)
    materials = synced.materials
    diffuse = {
        materials.names[m.material_ids[0]]: materials.kd[m.material_ids[0]] for m in synced.meshes
    }
    expected = hair_color(hair_absorption(0.6, 0.4, np.ones(3), 0.3), 0.3)
    assert expected[0] > expected[1] > expected[2]
    ratio = diffuse["melanin"] / expected
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-6)  # the colour, times one albedo
    ratio = diffuse["color"] / np.array([0.6, 0.3, 0.1])
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-6)
    assert any("light through the fibres is left out" in note for note in notes)


def _hair_lengths(mesh) -> set[float]:
    """The strand lengths (Hair Info) of a hair mesh read with Hair Info, rounded to mm."""
    return set(np.round(mesh.corner_hair[..., 1].ravel(), 3).tolist())


def _length_material():
    def length(nodes, links, color):
        links.new(nodes.new("ShaderNodeHairInfo").outputs["Length"], color)

    return _emitting("length", length)


def test_instanced_emitters_keep_their_own_hair(addon):
    """Three hairy planes (0.5, 1 and 1.5 m hair, systems of the same name) in a collection
    placed twice: each placement shows each plane's own hair (Blender hands the instances'
    objects out as copies at two alternating addresses)."""
    scene = bs.new_scene()
    bs.add_camera(scene)
    collection = bpy.data.collections.new("furry")
    material = _length_material()
    for index, length in enumerate((0.5, 1.0, 1.5)):
        plane = _hair_on_plane(scene)
        plane.data.materials.clear()
        plane.data.materials.append(material)
        plane.particle_systems[0].settings.hair_length = length
        plane.location.x = 3 * index
        scene.collection.objects.unlink(plane)
        collection.objects.link(plane)
    for x in (0.0, 10.0):
        empty = bpy.data.objects.new(f"placed {x}", None)
        empty.instance_type, empty.instance_collection = "COLLECTION", collection
        empty.location.x = x
        scene.collection.objects.link(empty)
    hair = [m for m in _synced().meshes if "/" in m.name]
    assert sorted(len(m.instances) for m in hair) == [2, 2, 2]
    assert sorted(round(max(_hair_lengths(m)), 1) for m in hair) == [0.5, 1.0, 1.5]


def test_geometry_nodes_instances_of_an_emitter_grow_no_hair(addon):
    """A hairy plane whose Geometry Nodes add three cube instances: one placement of hair
    (Blender lists the instances with the plane's particle systems; Cycles skips them)."""
    scene = bs.new_scene()
    bs.add_camera(scene)
    plane = _hair_on_plane(scene)
    tree = bpy.data.node_groups.new("scatter", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = tree.nodes, tree.links
    points = nodes.new("GeometryNodeMeshLine")
    points.inputs["Count"].default_value = 3
    instances = nodes.new("GeometryNodeInstanceOnPoints")
    join = nodes.new("GeometryNodeJoinGeometry")
    links.new(points.outputs[0], instances.inputs["Points"])
    links.new(nodes.new("GeometryNodeMeshCube").outputs[0], instances.inputs["Instance"])
    links.new(nodes.new("NodeGroupInput").outputs[0], join.inputs[0])
    links.new(instances.outputs[0], join.inputs[0])
    links.new(join.outputs[0], nodes.new("NodeGroupOutput").inputs[0])
    plane.modifiers.new("scatter", "NODES").node_group = tree
    hair = [m for m in _synced().meshes if "/" in m.name]
    assert [len(m.instances) for m in hair] == [1]


def test_a_hair_shape_of_one_keeps_the_root_radius_at_the_root_alone(addon):
    scene = bs.new_scene()
    bs.add_camera(scene)
    plane = _hair_on_plane(scene)
    plane.particle_systems[0].settings.shape = 1.0
    (hair,) = [m for m in _synced().meshes if "/" in m.name]
    sides = scene.whitted.hair_sides
    rings = hair.vertices.reshape(-1, sides, 3)
    spokes = np.linalg.norm(rings - rings.mean(axis=1, keepdims=True), axis=2).max(axis=1)
    tip = 0.5 * 0.04 * 0.5 * (np.pi / sides) / np.sin(np.pi / sides)  # Diameter Tip 0.5
    assert spokes.max() > 1.5 * tip  # the roots
    assert np.median(spokes) == pytest.approx(tip, rel=1e-3)  # everywhere else the tip's


def test_a_spiral_kinks_extra_keys_stay_on_the_strand(addon):
    """Spiral kink adds keys past a path's cache; Blender leaves them unset (the origin):
    they repeat the last key, as in Cycles, so no strand reaches back to the origin."""
    scene = bs.new_scene()
    bs.add_camera(scene)
    plane = _hair_on_plane(scene, children="INTERPOLATED")
    plane.location = (5.0, 5.0, 5.0)
    settings = plane.particle_systems[0].settings
    settings.kink, settings.kink_extra_steps = "SPIRAL", 4
    (hair,) = [m for m in _synced().meshes if "/" in m.name]
    assert np.abs(hair.vertices).max() < 3.0  # object space: about the 2 m plane
