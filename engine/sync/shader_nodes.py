"""Walk a material's shader nodes from the active Material Output into a Closure.

Known shaders: Principled, Diffuse, Glossy (and Anisotropic), Metallic, Glass, Refraction,
Transparent, Emission, Holdout, and Mix / Add Shader of these, also inside node groups
(links are followed into and out of groups, see shader_values.py). Anything else is approximated
by the material's viewport colour as a diffuse surface, and noted. An Image or Checker
Texture on the Principled Base Color or the Diffuse Color tints the diffuse part at hits
(see textures.py); other inputs take their constant value.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..tracer.color_nodes import ColorNode
from ..tracer.hair_color import hair_absorption, hair_color
from ..tracer.textures import (
    PER_HIT,
    ColorOp,
    coordinate_kinds,
    shows_attribute,
    texture_mean,
    value_mean,
)
from . import closures
from .closures import Closure
from .convert import rgb
from .shader_values import (
    Groups,
    active_output,
    group_key,
    has_input,
    input_value,
    reached_outputs,
    upstream,
)
from .textures import (
    BumpRef,
    ImageCache,
    NormalMapRef,
    TextureContext,
    TextureRef,
    bump_map,
    color_texture,
    mask_texture,
    normal_map,
)

HAIR_IOR = 1.55  # the Hair BSDF's fibres: the Principled Hair BSDF's default IOR
MAX_NESTING = 64  # deeper Mix/Add trees than this are cut off (and noted)
EMISSION_MEAN_FLOOR = 1e-6  # an emission texture's mean colour, at least (per channel)
# a metal's base colour texture's mean, per channel: at least the floor, and below 1 so
# that its rise toward grazing views, (1 - mean) for a smooth metal, can be spread over
# the texels as (1 - C) / (1 - mean)
METAL_MEAN_RANGE = (1e-3, 0.99)


def viewport_closure(material) -> Closure:
    """The material's viewport display settings read as a Principled BSDF."""
    color = material.diffuse_color
    return closures.principled(
        base=np.array(color[:3], dtype=np.float64),
        metallic=float(material.metallic),
        roughness=float(material.roughness),
        ior=1.5,
        transmission=0.0,
        alpha=float(color[3]),
        emission=np.zeros(3),
        specular_level=float(material.specular_intensity),
    )


class _Walker:
    """Turns one material's node graph into a closure, collecting approximation notes.

    Each node is reduced once: a node feeding several Mix/Add inputs (a shared sub-graph)
    reuses its closure, so the walk costs one visit per node, not one per path. Nodes
    inside node groups are told apart by the group nodes around them (:attr:`groups`, those
    of the node being reduced), since each use of a group has its own inputs.
    """

    def __init__(
        self, material, notes: list[str], images: ImageCache, reached: frozenset | None = None
    ) -> None:
        self.material = material
        self.notes = notes
        self.owner = f"material '{material.name}'"
        self.reduced: dict[tuple[int, ...], Closure] = {}  # group_key -> the node's closure
        self.groups: Groups = ()  # the group nodes around the node being reduced
        self.textures = TextureContext(notes, self.owner, images, reached, {})
        self.handlers: dict[str, Callable] = {
            "ShaderNodeBsdfPrincipled": self.principled,
            "ShaderNodeBsdfDiffuse": self.diffuse,
            "ShaderNodeBsdfGlossy": self.glossy,
            "ShaderNodeBsdfAnisotropic": self.glossy,
            "ShaderNodeBsdfMetallic": self.metallic,
            "ShaderNodeBsdfGlass": self.glass,
            "ShaderNodeBsdfRefraction": self.refraction,
            "ShaderNodeBsdfTransparent": self.transparent,
            "ShaderNodeEmission": self.emission_shader,
            "ShaderNodeBsdfHairPrincipled": self.principled_hair,
            "ShaderNodeBsdfHair": self.hair,
            "ShaderNodeHoldout": lambda node, depth: closures.holdout(),
            "ShaderNodeMixShader": self.mix,
            "ShaderNodeAddShader": self.add,
        }

    def value(self, node, name: str):
        return input_value(node, name, self.notes, self.owner, self.groups)

    def color(self, node, name: str) -> np.ndarray:
        return np.array(self.value(node, name), dtype=np.float64)

    def texture(self, node, name: str) -> TextureRef | None:
        """The texture driving colour input ``name``, or None."""
        return color_texture(node, name, self.textures, self.groups)

    def mask(self, node, name: str) -> TextureRef | None:
        """The texture whose luminance drives scalar input ``name``, or None."""
        return mask_texture(node, name, self.textures, self.groups)

    def emission(self, node, color: str, strength: str) -> Closure:
        """The emission of colour input x strength input: with a texture on the colour,
        the surface glows with the texture at hits and lights others with its mean colour
        (noted)."""
        power = self.value(node, strength)
        ref = self.texture(node, color)
        if ref is None:
            return Closure(emission=self.color(node, color) * power)
        # A channel averaging below 0 (a noise that is not normalized) lights (next to)
        # nothing but still glows with the texture: the floor keeps colour / mean finite.
        average = texture_mean(ref.texture)
        # a colour attribute's light is the meshes' colours (objects._mesh_lights), and a
        # texture of the hit or the ray (a Light Path's Is Camera Ray) may glow where its
        # mean is 0: keep them whatever the mean, as long as they glow at all
        attribute = shows_attribute(ref.texture)
        kept = attribute or bool(coordinate_kinds(ref.texture) & PER_HIT)
        if not (average * power).any() and not (kept and np.any(power)):
            return Closure(emission=average * power)
        dark = average <= 0.0 if kept else average < 0.0
        mean = np.where(dark, EMISSION_MEAN_FLOOR, average)
        self.notes.append(
            f"{self.owner}: the emission texture {ref.texture.name} of {node.name} lights the "
            "scene with its mean colour"
        )
        return Closure(emission=mean * power, emission_texture=ref, emission_mean=mean)

    def roughness(self, node) -> tuple[float, TextureRef | None]:
        """The Roughness input's value and the texture driving it (None: the value is all).
        A texture sets the highlight's exponent at hits; the mirror decision and the layer
        albedo take the texture's mean roughness (noted)."""
        ref = self.texture(node, "Roughness")
        if ref is None:
            return self.value(node, "Roughness"), None
        mean = float(np.clip(value_mean(ref.texture), 0.0, 1.0))
        self.notes.append(
            f"{self.owner}: the Roughness texture of {node.name} sets the highlight per hit; "
            f"the mirror and the layer take its mean roughness {mean:.2f}"
        )
        return mean, ref

    def textured_color(self, node, name: str) -> tuple[np.ndarray, TextureRef | None]:
        """A colour input's value and the texture driving it (None: its value is used)."""
        texture = self.texture(node, name)
        if texture is None:
            return self.color(node, name), None
        return np.array(rgb(node.inputs[name].default_value)), texture

    def closure(self, socket, depth: int = 0) -> Closure:
        """The closure arriving at a shader socket; black when nothing is connected."""
        source = upstream(socket, self.groups)
        if source.node is None:
            return closures.black()
        key = group_key(source.node, source.groups)
        if key not in self.reduced:
            outer, self.groups = self.groups, source.groups
            try:
                self.reduced[key] = self._reduce(source.node, depth)
            finally:
                self.groups = outer
        return self.reduced[key]

    def _reduce(self, node, depth: int) -> Closure:
        """The closure of one shader node (inputs walked through :meth:`closure`)."""
        if depth > MAX_NESTING:
            self.notes.append(f"{self.owner}: shader tree deeper than {MAX_NESTING}, cut off")
            return closures.black()
        if node.mute:
            through = [link for link in node.internal_links if link.from_socket.type == "SHADER"]
            return self.closure(through[0].from_socket, depth + 1) if through else closures.black()
        handler = self.handlers.get(node.bl_idname)
        if handler is None:
            self.notes.append(
                f"{self.owner}: {node.bl_idname} '{node.name}' approximated by the "
                f"viewport colour as a diffuse surface"
            )
            return viewport_closure(self.material)
        return handler(node, depth)

    def principled(self, node, depth: int) -> Closure:
        optional = {
            name: self.value(node, name)
            for name in ("Specular IOR Level", "Specular Tint")
            if has_input(node, name)
        }
        tint = optional.get("Specular Tint")
        base, texture = self.textured_color(node, "Base Color")
        roughness, roughness_texture = self.roughness(node)
        metallic = self.value(node, "Metallic")
        transmission = self.value(node, "Transmission Weight")
        glow = self.emission(node, "Emission Color", "Emission Strength")
        mask = self.mask(node, "Alpha")
        glass = transmission * (1.0 - metallic)
        coat = self.coat(node)
        metal_mean = None  # all metal: the texture is its reflectance, tinting the reflection
        if texture is not None and metallic >= 1.0 and coat is None:
            base = metal_mean = self._metal_mean(texture)
        for part, weight in (("metallic", metallic), ("glass", glass)):
            if texture is not None and weight > 0.0 and metal_mean is None:
                self.notes.append(
                    f"{self.owner}: the {part} part of {node.name} takes the Base Color's "
                    "own value; its texture tints the diffuse part"
                )
        closure = closures.principled(
            base=base,
            metallic=metallic,
            roughness=roughness,
            ior=self.value(node, "IOR"),
            transmission=transmission,
            alpha=1.0 if mask is not None else self.value(node, "Alpha"),
            emission=glow.emission,
            specular_level=optional.get("Specular IOR Level", 0.5),
            specular_tint=None if tint is None else np.array(tint),
            texture=texture,
            coat=coat,
        )
        return self._masked(
            node,
            replace(
                closure,
                normal_map=self.normal_map(node),
                bump=self.bump(node),
                roughness_texture=roughness_texture,
                emission_texture=glow.emission_texture,
                emission_mean=glow.emission_mean,
                glossy_tint_mean=metal_mean,
            ),
            mask,
        )

    def coat(self, node) -> closures.Coat | None:
        """The Principled BSDF's coat, or None without one (weight 0, or Blender 4.0's
        inputs); its Normal input is noted when linked."""
        if not has_input(node, "Coat Weight"):
            return None
        weight = self.value(node, "Coat Weight")
        if weight <= 0.0:
            return None
        if node.inputs["Coat Normal"].is_linked:
            self.notes.append(f"{self.owner}: the Coat Normal of {node.name} is ignored")
        return closures.Coat(
            weight,
            self.value(node, "Coat Roughness"),
            self.value(node, "Coat IOR"),
            self.color(node, "Coat Tint"),
        )

    def diffuse(self, node, depth: int) -> Closure:
        texture = self.texture(node, "Color")
        bends = {"normal_map": self.normal_map(node), "bump": self.bump(node)}
        if texture is None:
            return Closure(diffuse=self.color(node, "Color"), **bends)
        return Closure(diffuse=np.ones(3), texture=texture, **bends)

    def glossy(self, node, depth: int) -> Closure:
        roughness, roughness_texture = self.roughness(node)
        closure = closures.glossy(self.color(node, "Color"), roughness)
        return replace(
            closure,
            normal_map=self.normal_map(node),
            bump=self.bump(node),
            roughness_texture=roughness_texture,
        )

    def principled_hair(self, node, depth: int) -> Closure:
        """The Principled Hair BSDF as a Principled BSDF of the hair's colour, its Roughness
        and IOR (the primary reflection as the highlight; the lobes through the fibre are
        left out, noted). The colour is what Cycles' Direct Coloring takes in: the Color
        input, or for the other parametrizations the colour whose absorption Cycles would
        derive, exp(-sqrt(sigma) f(radial roughness)) (tracer.hair_color)."""
        roughness = self.value(node, "Roughness")
        radial = roughness
        if node.model == "CHIANG" and has_input(node, "Radial Roughness"):
            radial = self.value(node, "Radial Roughness")
        texture = None
        if node.parametrization == "COLOR":
            color, texture = self.textured_color(node, "Color")
        elif node.parametrization == "MELANIN":
            sigma = hair_absorption(
                self.value(node, "Melanin"),
                self.value(node, "Melanin Redness"),
                self.color(node, "Tint"),
                radial,
            )
            color = hair_color(sigma, radial)
        else:
            color = hair_color(self.color(node, "Absorption Coefficient"), radial)
        self.notes.append(
            f"{self.owner}: {node.name} shades as a Principled BSDF of colour "
            f"({', '.join(f'{c:.3f}' for c in color)}): the light through the fibres is "
            "left out"
        )
        return _hair_closure(color, texture, roughness, self.value(node, "IOR"))

    def hair(self, node, depth: int) -> Closure:
        """The (Kajiya-Kay style) Hair BSDF as a Principled BSDF of its Color and
        RoughnessU, both components alike (noted)."""
        color, texture = self.textured_color(node, "Color")
        self.notes.append(
            f"{self.owner}: {node.name} ({node.component.lower()}) shades as a Principled "
            "BSDF of its colour"
        )
        return _hair_closure(color, texture, self.value(node, "RoughnessU"), HAIR_IOR)

    def metallic(self, node, depth: int) -> Closure:
        """The Metallic BSDF as the Principled BSDF's metal of reflectance F0 facing the
        view: its Base Color (F82 Tint; the Edge Tint, which only lowers the reflectance
        near grazing views, is left out), or for a Physical Conductor of complex index
        n + ik, per channel ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2)."""
        texture, mean = None, None
        if node.fresnel_type == "PHYSICAL_CONDUCTOR":
            n, k = self.color(node, "IOR"), self.color(node, "Extinction")
            f0 = ((n - 1.0) ** 2 + k * k) / np.maximum((n + 1.0) ** 2 + k * k, 1e-12)
        else:
            f0, texture = self.textured_color(node, "Base Color")
            if texture is not None:
                f0 = mean = self._metal_mean(texture)
        roughness, roughness_texture = self.roughness(node)
        closure = closures.principled(
            base=np.clip(f0, 0.0, 1.0),
            metallic=1.0,
            roughness=roughness,
            ior=1.5,
            transmission=0.0,
            alpha=1.0,
            emission=np.zeros(3),
        )
        return replace(
            closure,
            texture=texture,
            glossy_tint_mean=mean,
            normal_map=self.normal_map(node),
            bump=self.bump(node),
            roughness_texture=roughness_texture,
        )

    @staticmethod
    def _metal_mean(texture: TextureRef) -> np.ndarray:
        """The mean colour of a metal's base colour texture, in METAL_MEAN_RANGE per
        channel: the reflectance the metal's terms hold (its hits take C / mean of them)."""
        return np.clip(texture_mean(texture.texture), *METAL_MEAN_RANGE)

    def bump(self, node) -> BumpRef | None:
        """The Bump node with a height texture on the shader's Normal input, or None."""
        return bump_map(node, self.textures, self.groups)

    def normal_map(self, node) -> NormalMapRef | None:
        """The tangent-space normal map on the shader's Normal input, or None."""
        return normal_map(node, self.textures, self.groups)

    def glass(self, node, depth: int) -> Closure:
        self._smooth_note(node)
        return closures.glass(self.color(node, "Color"), self.value(node, "IOR"))

    def refraction(self, node, depth: int) -> Closure:
        self._smooth_note(node)
        return closures.refraction(self.color(node, "Color"), self.value(node, "IOR"))

    def _smooth_note(self, node) -> None:
        """Note a linked Normal on a refracting shader: glass refracts about the surface's
        own shading normal."""
        normal = node.inputs.get("Normal")
        if normal is not None and upstream(normal, self.groups).node is not None:
            self.notes.append(f"{self.owner}: the Normal of {node.name} is ignored")

    def transparent(self, node, depth: int) -> Closure:
        return closures.transparent(self.color(node, "Color"))

    def emission_shader(self, node, depth: int) -> Closure:
        return self.emission(node, "Color", "Strength")

    def mix(self, node, depth: int) -> Closure:
        first = self.closure(node.inputs[1], depth + 1)
        second = self.closure(node.inputs[2], depth + 1)
        mask = self.mask(node, "Fac")
        if mask is not None and closures.is_clear(first) and second.alpha_texture is None:
            return self._masked(node, second, mask)  # a cut-out: Fac is the opacity
        if mask is not None and closures.is_clear(second) and first.alpha_texture is None:
            return self._masked(node, first, _inverted(mask))  # a cut-out: 1 - Fac is
        if mask is not None:  # both shaded at each hit, weighted by the texture there
            fac = float(np.clip(value_mean(mask.texture), 0.0, 1.0))
            mixed = self._combined(node, first, second, 1.0 - fac, fac)
            return replace(mixed, mix=(first, second, mask))
        fac = float(np.clip(self.value(node, "Fac"), 0.0, 1.0))
        self._note_fixed_mixes(node, first, second)
        return self._combined(node, first, second, 1.0 - fac, fac)

    def add(self, node, depth: int) -> Closure:
        first = self.closure(node.inputs[0], depth + 1)
        second = self.closure(node.inputs[1], depth + 1)
        self._note_fixed_mixes(node, first, second)
        return self._combined(node, first, second, 1.0, 1.0)

    def _note_fixed_mixes(self, node, *parts: Closure) -> None:
        """Note per-hit Mix Shaders that ``node`` (an Add, or a Mix at a constant factor)
        combines with others: they are read at their factor textures' means there."""
        if any(part.mix is not None for part in parts):
            self.notes.append(
                f"{self.owner}: {node.name} combines a Mix Shader whose factor is a texture; "
                "there it mixes at the texture's mean"
            )

    def _masked(self, node, closure: Closure, mask: TextureRef | None) -> Closure:
        """``closure`` cut out by ``mask`` (None: as it is), with notes where the cut-out is
        approximate: a glowing surface lights others with the mask's mean opacity, and
        a refracting one refracts in its clear texels too."""
        if mask is None:
            return closure
        if closure.emission.any():
            self.notes.append(
                f"{self.owner}: {node.name}'s emission lights the scene with its alpha mask's "
                "mean opacity"
            )
        if closure.refract > 0.0:
            self.notes.append(
                f"{self.owner}: the alpha mask of {node.name} cuts out its opaque part only; "
                "its glass refracts also where the mask is clear"
            )
        return replace(closure, alpha_texture=mask)

    def _combined(self, node, a: Closure, b: Closure, wa: float, wb: float) -> Closure:
        maps = {
            tuple(None if ref is None else ref.texture.key for ref in (c.normal_map, c.bump))
            for c in (a, b)
        }
        if len(maps) > 1:
            self.notes.append(
                f"{self.owner}: {node.name} mixes shaders with different normals; the first "
                "normal map bends both"
            )
        roughness = {
            None if r is None else r.key for r in (a.roughness_texture, b.roughness_texture)
        }
        if len(roughness) > 1:
            self.notes.append(
                f"{self.owner}: {node.name} mixes highlights of different roughness; the "
                "stronger one's roughness texture sets both"
            )
        masks = {None if c.alpha_texture is None else c.alpha_texture.key for c in (a, b)}
        if len(masks) > 1 and wa > 0.0 and wb > 0.0:
            self.notes.append(
                f"{self.owner}: {node.name} mixes shaders with different alpha masks (or one "
                "without); the first mask cuts out both"
            )
        if closures.mixes_textures(a, b, wa, wb):
            self.notes.append(
                f"{self.owner}: {node.name} mixes diffuse parts of different textures; "
                "the stronger one's texture tints both"
            )
        summed = closures.add(a, b, wa, wb)
        metals = (a.glossy_tint_mean is not None) + (b.glossy_tint_mean is not None)
        if metals and summed.glossy_tint_mean is None:
            self.notes.append(
                f"{self.owner}: {node.name} mixes a textured metal with a shader that "
                "reflects; the metal takes its texture's mean colour"
            )
        return summed


def material_closure(material, notes: list[str], images: ImageCache | None = None) -> Closure:
    """The closure of a material as Cycles would shade it (linear RGB, effective weights).

    Without a node tree or an active Material Output the viewport colour is used; an
    output with nothing connected to Surface is black, as in Cycles.
    """
    output = active_output(material)
    if output is None:
        return viewport_closure(material)
    surface = output.inputs["Surface"]
    images = ImageCache() if images is None else images
    return _Walker(material, notes, images, reached_outputs(surface)).closure(surface)


def _hair_closure(
    color: np.ndarray, texture: TextureRef | None, roughness: float, ior: float
) -> Closure:
    """What the hair shaders shade as: an opaque dielectric Principled BSDF of the hair's
    colour (its texture, when the colour is textured)."""
    return closures.principled(
        base=color,
        metallic=0.0,
        roughness=roughness,
        ior=ior,
        transmission=0.0,
        alpha=1.0,
        emission=np.zeros(3),
        texture=texture,
    )


def _inverted(mask: TextureRef) -> TextureRef:
    """The mask 1 - ``mask`` (an opacity from the factor of a Mix Shader whose second input
    is the clear one)."""
    opacity = ColorOp(ColorNode.INVERT, (1.0, mask.texture), name=f"1 - {mask.texture.name}")
    return TextureRef((*mask.key, "inverted"), opacity)
