"""Shader closures reduced to Whitted's terms, and their conversion to a materials row.

A :class:`Closure` holds *effective* weights as Cycles would apply them (e.g. the diffuse
part of a half-transmissive Principled BSDF is ``c * 0.5``); they mix linearly, as the Mix
and Add shaders do. :func:`to_row` divides the opaque terms (Ka, Kd, Kr) by the opacity,
because the tracer multiplies them by ``alpha``; the highlight Ks and the emission Le are
stored as they are, because the tracer scales neither. See docs/materials.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..tracer.color_nodes import LUMINANCE
from ..tracer.lobes import blinn_phong_albedo, shininess_from_roughness
from ..tracer.scene import FresnelMode
from .textures import BumpRef, NormalMapRef, TextureRef

MIRROR_ROUGHNESS = 0.1  # below this roughness a glossy lobe also traces a mirror ray


def _zero() -> np.ndarray:
    return np.zeros(3)


@dataclass
class Closure:
    """Effective weights of one shader, linear RGB per channel."""

    diffuse: np.ndarray = field(default_factory=_zero)  # Lambert albedo
    specular: np.ndarray = field(default_factory=_zero)  # Blinn-Phong highlight reflectance
    glossy_albedo: np.ndarray = field(default_factory=_zero)  # the highlight lobe's albedo (Ka)
    # the part of ``glossy_albedo`` of lobes that also trace mirror rays: those see the world
    # through them, so the ambient Ka leaves it out
    mirrored: np.ndarray = field(default_factory=_zero)
    # the angular width (radians) of the lobes in ``mirrored``: their GGX alpha, r^2 (0 for
    # a perfect mirror), by which lamps with a size are drawn by the mirror ray or the glint
    mirrored_width: float = 0.0
    shininess: float = 1.0  # Blinn-Phong exponent
    # the exponent of the lobes not in ``mirrored`` (the rough ones, whose albedo the ambient
    # term's glossy share holds): the lobe the world's light is read with
    rough_shininess: float = 1.0
    mirror: np.ndarray = field(default_factory=_zero)  # mirror reflectance
    opacity: float = 1.0  # the opaque fraction (what the tracer calls alpha)
    refract: float = 0.0  # fraction refracted with ``ior`` (Fresnel-split)
    cutout: float = 0.0  # fraction passing straight through (ior 1)
    # sum over the parts of each one's transmitted fraction (refract + cutout) x the colour
    # it tints the light with at a crossing
    transmitted: np.ndarray = field(default_factory=_zero)
    # sum over the refracting parts of each one's refract x the colour of its Fresnel
    # reflection (a Glass BSDF's colour; white for the Principled BSDF's glass)
    refract_reflection: np.ndarray = field(default_factory=_zero)
    ior: float = 1.5
    fresnel: FresnelMode = FresnelMode.EXACT
    emission: np.ndarray = field(default_factory=_zero)  # radiance, W/(m^2 sr)
    holdout: float = 0.0  # the Holdout shader's share: the camera sees the film clear there
    # the texture whose colour multiplies ``diffuse`` at hits; None: untextured
    texture: TextureRef | None = None
    normal_map: NormalMapRef | None = None  # bends the shading normal at hits
    bump: BumpRef | None = None  # then bends it by a height texture
    roughness_texture: TextureRef | None = None  # the highlight's roughness at hits
    alpha_texture: TextureRef | None = None  # a mask whose luminance scales the opacity
    # the texture whose colour the emission shows at hits, and its mean colour (``emission``
    # is made with the mean: what the surface lights the scene with)
    emission_texture: TextureRef | None = None
    emission_mean: np.ndarray = field(default_factory=lambda: np.ones(3))
    # where ``texture`` is a metal's base colour (its reflectance F0), that texture's mean
    # colour (what the reflection terms hold): the highlight, the mirror and the world light
    # the surface reflects take C / mean at hits; None: the texture tints the diffuse part
    glossy_tint_mean: np.ndarray | None = None
    # a Mix Shader whose factor varies per hit: (first, second, the factor's texture); the
    # rest of the closure is the mix at the socket's factor (shadows, passes, emitted light)
    mix: tuple | None = None
    # Fresnel's rise toward grazing views (engine.tracer.grazing): what ``glossy_albedo``,
    # ``mirror``, ``specular`` and ``diffuse`` gain (the diffuse: lose) seen at grazing, and
    # the rise's shape: the share ``grazing_dielectric`` of it exact Fresnel of index ratio
    # ``grazing_eta``, the rest Schlick's
    glossy_rise: np.ndarray = field(default_factory=_zero)
    mirror_rise: np.ndarray = field(default_factory=_zero)
    specular_rise: np.ndarray = field(default_factory=_zero)
    diffuse_rise: np.ndarray = field(default_factory=_zero)
    emission_rise: np.ndarray = field(default_factory=_zero)  # a coat's fall of what glows below
    grazing_eta: float = 1.0
    grazing_dielectric: float = 0.0
    # the exponent of the lobes whose rise the world's light and the diffuse follow (the
    # rough ones': a mirror's rise is its own), for the share of the rise a lobe keeps
    grazing_shininess: float = 1.0


def layer_albedo(f0: np.ndarray, roughness: float) -> np.ndarray:
    """Albedo seen head on of Cycles' Multiscatter GGX reflection with normal-incidence
    reflectance f0, as the layer both reflects it and takes it from the diffuse below
    (docs/materials.md):

        Ew  = 1 - 0.67 r^2.5                   white single-scatter albedo (shadowing loss)
        Fms = f0 Ew / (1 - f0 (1-Ew))           Kulla-Conty multiple-scattering Fresnel
        E   = f0 (Ew + Fms (1-Ew))

    (fitted to Cycles 5.3 head on: within 5% for f0 in {0.02, 0.04, 0.08, 0.5, 0.9},
    roughness 0 to 1).
    Toward grazing views E rises, by :func:`layer_rise`.
    """
    r = float(np.clip(roughness, 0.0, 1.0))
    f0 = np.clip(f0, 0.0, 1.0)
    ew = 1.0 - 0.67 * r**2.5
    fms = f0 * ew / (1.0 - f0 * (1.0 - ew))
    return f0 * (ew + fms * (1.0 - ew))


def layer_rise(f0: np.ndarray, roughness: float) -> np.ndarray:
    """What the layer albedo of :func:`layer_albedo` gains from head on to grazing views,
    per channel: Fresnel's rise ``1 - f0`` kept as the layer keeps its f0, ``E / f0`` (Cycles
    5.3: the rise of a rough layer is its smooth rise times that share, the lobe's own
    damping aside, within 3% over f0 0.02 to 0.08). A channel of f0 = 0 still rises to
    white, as a black metal or a black Specular Tint's channel does in Cycles; a layer
    that is not there (Specular IOR Level 0) is the caller's to leave out."""
    f0 = np.clip(np.asarray(f0, np.float64), 0.0, 1.0)
    safe = np.maximum(f0, 1e-6)
    return layer_albedo(safe, roughness) / safe * (1.0 - f0)


def dielectric_eta(f0: float) -> float:
    """The index ratio whose normal-incidence Fresnel reflectance is ``f0``:
    (1 + sqrt f0) / (1 - sqrt f0) (1 for f0 = 0: no reflection at any angle)."""
    root = float(np.sqrt(np.clip(f0, 0.0, 0.99)))
    return (1.0 + root) / (1.0 - root)


def glossy(color: np.ndarray, roughness: float, rise: np.ndarray | None = None) -> Closure:
    """A glossy lobe of albedo ``color``: a highlight (Ks = color over the Blinn-Phong lobe's
    own albedo, so the lobe reflects ``color``), plus a mirror ray when it is smooth enough;
    ``rise`` (None: none) is what its albedo gains toward grazing views."""
    smooth = roughness < MIRROR_ROUGHNESS
    mirror = color if smooth else _zero()
    rise = _zero() if rise is None else rise
    n = float(shininess_from_roughness(roughness))
    rho = float(blinn_phong_albedo(n))
    return Closure(
        specular=color / rho,
        glossy_albedo=color,
        mirrored=mirror,
        mirrored_width=float(roughness) ** 2 if smooth else 0.0,
        shininess=n,
        rough_shininess=n,
        mirror=mirror,
        glossy_rise=rise,
        mirror_rise=rise if smooth else _zero(),
        specular_rise=rise / rho,
        grazing_shininess=n,
    )


def principled(
    base: np.ndarray,
    metallic: float,
    roughness: float,
    ior: float,
    transmission: float,
    alpha: float,
    emission: np.ndarray,
    specular_level: float = 0.5,
    specular_tint: np.ndarray | None = None,
    texture: TextureRef | None = None,
    coat: Coat | None = None,
) -> Closure:
    """The Principled BSDF's diffuse, specular and transmission split.

    The glass part tints the light it refracts by sqrt(c) at each crossing (Cycles: a ray
    through a slab or a solid leaves with c, c clamped to 1) and its reflection by the
    specular tint.
    Dielectric F0 = ((ior-1)/(ior+1))^2 * 2 * level * tint, metallic F0 = c, each turned into
    its layer albedo E (:func:`layer_albedo`); Kd = c (1-m)(1-t) a (1 - max E_dielectric) (the
    layer takes its albedo from the diffuse below, as Cycles does); the highlight's albedo is
    (E_dielectric (1-m)(1-t) + E_metal m) a and Ks that albedo over the Blinn-Phong lobe's;
    the mirror keeps F0. The refracted fraction is a t (1-m); 1 - a passes straight through.
    With a ``texture`` on the base colour the diffuse part is made with c = 1 and the
    texture's colour multiplies it at hits (the metallic parts keep ``base``). A ``coat``
    is layered on top (see :func:`coated`).
    """
    tint = np.ones(3) if specular_tint is None else specular_tint
    m, t, a = (float(np.clip(v, 0.0, 1.0)) for v in (metallic, transmission, alpha))
    f0_level = ((ior - 1.0) / (ior + 1.0)) ** 2 * 2.0 * specular_level
    f0_dielectric = f0_level * tint
    e_dielectric = layer_albedo(f0_dielectric, roughness)
    dielectric, metal = (1.0 - m) * (1.0 - t) * a, m * a
    albedo = e_dielectric * dielectric + layer_albedo(base, roughness) * metal
    # toward grazing views the dielectric layer rises by exact Fresnel to white (the tint
    # only tints it head on), the metal by Schlick's; Specular IOR Level 0 has no layer
    # (a mirror's own Fresnel rises by all of 1 - F0)
    present = 1.0 if f0_level > 0.0 else 0.0
    smooth = roughness < MIRROR_ROUGHNESS
    unit_rise = (1.0 - f0_dielectric if smooth else layer_rise(f0_dielectric, roughness)) * present
    metal_rise = 1.0 - np.clip(base, 0.0, 1.0) if smooth else layer_rise(base, roughness)
    rise_dielectric = unit_rise * dielectric
    rise = rise_dielectric + metal_rise * metal
    lobe = glossy(albedo, roughness, rise)
    diffuse_base = np.ones(3) if texture is not None else base
    # the diffuse keeps what the layer above leaves it, 1 - max E, at every view: linear in
    # the rise between head on and grazing (where E + rise <= 1)
    diffuse = diffuse_base * (dielectric * (1.0 - float(np.max(e_dielectric))))
    grazing = float(min(1.0, np.max(e_dielectric + unit_rise)))
    diffuse_grazing = diffuse_base * (dielectric * (1.0 - grazing))
    closure = replace(
        lobe,
        mirror=(f0_dielectric * (1.0 - m) * (1.0 - t) + base * m) * a if smooth else _zero(),
        diffuse=diffuse,
        diffuse_rise=diffuse_grazing - diffuse,
        grazing_eta=dielectric_eta(f0_level),
        grazing_dielectric=_share(luminance(rise_dielectric), luminance(rise)),
        opacity=a * (1.0 - t * (1.0 - m)),
        refract=a * t * (1.0 - m),
        cutout=1.0 - a,
        transmitted=a * t * (1.0 - m) * np.sqrt(np.clip(base, 0.0, 1.0)) + (1.0 - a),
        refract_reflection=a * t * (1.0 - m) * tint,
        ior=ior,
        emission=emission * a,
        texture=texture,
    )
    return closure if coat is None or coat.weight <= 0.0 else coated(closure, coat, a)


@dataclass(frozen=True)
class Coat:
    """The Principled BSDF's coat: a clear dielectric layer on top of the base."""

    weight: float
    roughness: float
    ior: float
    tint: np.ndarray  # linear RGB


def coated(base: Closure, coat: Coat, alpha: float) -> Closure:
    """``base`` under a coat, as Cycles 5.3 layers it (measured head-on): the coat
    reflects ``w E(F0, r)`` (F0 = ((ior-1)/(ior+1))^2, E the layer albedo) and the base's
    reflection and emission are scaled by what passes the coat, ``(1 - w) + w tint (1 -
    F0)`` (for w = 0.5 and a tint of 0.2: 0.596 in Cycles, seen face on; Cycles darkens
    the base more toward grazing views); light refracted through it by
    ``(1 - w) + w sqrt(tint) (1 - F0)`` at each crossing (the tint once through a solid).

    A smooth coat (roughness below 0.1) is a mirror of ``w F0``: with one highlight lobe per
    material, the base keeps its own highlight and the coat adds only its mirror (the
    coat's glint of lights is left out) unless the base has no highlight."""
    w = float(np.clip(coat.weight, 0.0, 1.0))
    f0 = ((coat.ior - 1.0) / (coat.ior + 1.0)) ** 2
    e_coat = layer_albedo(np.full(3, f0), coat.roughness)
    unit_rise = layer_rise(np.full(3, f0), coat.roughness) if f0 > 0.0 else _zero()
    rise = w * alpha * unit_rise
    tint = np.clip(coat.tint, 0.0, None)
    under = (1.0 - w) + w * tint * (1.0 - f0)
    smooth = coat.roughness < MIRROR_ROUGHNESS
    coat_n = float(shininess_from_roughness(coat.roughness))
    # what the coat's reflectance gains toward grazing views (a mirror's all of 1 - f0)
    coat_gain = np.full(3, 1.0 - f0) * (f0 > 0.0) if smooth else unit_rise
    mirror = np.full(3, w * alpha * f0) if smooth else _zero()
    mirror_rise = w * alpha * coat_gain if smooth else _zero()
    if smooth and base.specular.any():
        layer = Closure(
            mirror=mirror, mirror_rise=mirror_rise, glossy_rise=mirror_rise, opacity=0.0
        )
    else:
        layer = replace(
            glossy(w * alpha * e_coat, coat.roughness, rise),
            mirror=mirror,
            mirror_rise=mirror_rise,
            opacity=0.0,
        )
    layer = replace(
        layer,
        grazing_eta=dielectric_eta(f0),
        grazing_dielectric=1.0,
        grazing_shininess=coat_n,
    )
    # what the coat reflects more toward grazing views, the base loses: under what passes
    # the coat there, (1 - w) + w tint (1 - f0 - its gain), a term X + X_rise S seen through
    # it is its product with what passes, taken linear in S between head on and grazing
    grazing_under = np.maximum(under - w * tint * coat_gain, 0.0)

    def through(value: np.ndarray, value_rise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return value * under, (value + value_rise) * grazing_under - value * under

    diffuse, diffuse_rise = through(base.diffuse, base.diffuse_rise)
    specular, specular_rise = through(base.specular, base.specular_rise)
    glossy_albedo, glossy_rise = through(base.glossy_albedo, base.glossy_rise)
    mirror, mirror_rise_base = through(base.mirror, base.mirror_rise)
    emission, emission_rise = through(base.emission, base.emission_rise)
    # the base's rise under the coat is its own, dimmed, plus its fall by the coat's rise:
    # its world light and diffuse follow the damping of the larger of the two
    own = luminance(np.abs(base.glossy_rise) + np.abs(base.diffuse_rise)) * float(
        np.max(grazing_under)
    )
    fallen = luminance(
        (base.glossy_albedo + base.diffuse + base.emission) * np.abs(under - grazing_under)
    )
    lowered_n = (
        (own * base.grazing_shininess + fallen * coat_n) / (own + fallen)
        if own + fallen > 0.0
        else base.grazing_shininess
    )
    lowered = replace(
        base,
        grazing_shininess=lowered_n,
        diffuse=diffuse,
        specular=specular,
        glossy_albedo=glossy_albedo,
        mirrored=base.mirrored * under,
        mirror=mirror,
        emission=emission,
        emission_rise=emission_rise,
        transmitted=base.transmitted * ((1.0 - w) + w * np.sqrt(tint) * (1.0 - f0)),
        glossy_rise=glossy_rise,
        mirror_rise=mirror_rise_base,
        specular_rise=specular_rise,
        diffuse_rise=diffuse_rise,
    )
    return add(lowered, layer)


def glass(color: np.ndarray, ior: float) -> Closure:
    """Cycles' Glass BSDF: ``color`` tints both its Fresnel reflection and its refraction,
    at every crossing."""
    return Closure(
        opacity=0.0,
        refract=1.0,
        transmitted=color,
        refract_reflection=color,
        ior=ior,
        fresnel=FresnelMode.EXACT,
    )


def refraction(color: np.ndarray, ior: float) -> Closure:
    """Cycles' Refraction BSDF: all light refracted (no Fresnel split), tinted by ``color``
    at every crossing."""
    return replace(glass(color, ior), fresnel=FresnelMode.CONSTANT)


def transparent(color: np.ndarray) -> Closure:
    """Cycles' Transparent BSDF: light passes straight through, tinted by ``color``."""
    return Closure(
        opacity=0.0, cutout=1.0, transmitted=color, ior=1.0, fresnel=FresnelMode.CONSTANT
    )


def black() -> Closure:
    return Closure()


def holdout() -> Closure:
    """The Holdout shader: black and opaque, and clear film where the camera sees it."""
    return Closure(holdout=1.0)


def is_clear(closure: Closure) -> bool:
    """Whether the closure lets all light straight through untinted (a white Transparent
    BSDF) and adds nothing of its own."""
    return (
        closure.opacity == 0.0
        and closure.refract == 0.0
        and closure.cutout >= 1.0 - 1e-6
        and np.allclose(closure.transmitted, 1.0)
        and not closure.emission.any()
        and closure.alpha_texture is None
    )


def luminance(c: np.ndarray) -> float:
    """Rec.709 luminance of a linear RGB colour."""
    return float(np.dot(c, LUMINANCE))


def add(a: Closure, b: Closure, wa: float = 1.0, wb: float = 1.0) -> Closure:
    """wa*a + wb*b: colours and fractions add; the exponent follows the stronger highlight,
    the IOR and Fresnel mode the more refractive part."""
    spec_a, spec_b = wa * luminance(a.specular), wb * luminance(b.specular)
    shininess = (
        (spec_a * a.shininess + spec_b * b.shininess) / (spec_a + spec_b)
        if spec_a + spec_b > 0.0
        else max(a.shininess, b.shininess)
    )
    refractive = a if wa * a.refract >= wb * b.refract else b
    mirrored_a, mirrored_b = wa * luminance(a.mirrored), wb * luminance(b.mirrored)
    mirrored_width = (
        (mirrored_a * a.mirrored_width + mirrored_b * b.mirrored_width) / (mirrored_a + mirrored_b)
        if mirrored_a + mirrored_b > 0.0
        else 0.0
    )
    rough_a = wa * luminance(np.maximum(a.glossy_albedo - a.mirrored, 0.0))
    rough_b = wb * luminance(np.maximum(b.glossy_albedo - b.mirrored, 0.0))
    rough_shininess = (
        (rough_a * a.rough_shininess + rough_b * b.rough_shininess) / (rough_a + rough_b)
        if rough_a + rough_b > 0.0
        else float(shininess)
    )
    glow = _textured_glow(a, b, wa, wb)
    rise_a, rise_b = wa * _rise_weight(a), wb * _rise_weight(b)
    dielectric_a, dielectric_b = rise_a * a.grazing_dielectric, rise_b * b.grazing_dielectric
    return Closure(
        diffuse=wa * a.diffuse + wb * b.diffuse,
        specular=wa * a.specular + wb * b.specular,
        glossy_albedo=wa * a.glossy_albedo + wb * b.glossy_albedo,
        mirrored=wa * a.mirrored + wb * b.mirrored,
        mirrored_width=float(mirrored_width),
        shininess=float(shininess),
        rough_shininess=float(rough_shininess),
        mirror=wa * a.mirror + wb * b.mirror,
        opacity=min(1.0, wa * a.opacity + wb * b.opacity),
        refract=wa * a.refract + wb * b.refract,
        cutout=wa * a.cutout + wb * b.cutout,
        transmitted=wa * a.transmitted + wb * b.transmitted,
        refract_reflection=wa * a.refract_reflection + wb * b.refract_reflection,
        ior=refractive.ior,
        fresnel=refractive.fresnel,
        emission=wa * a.emission + wb * b.emission,
        holdout=wa * a.holdout + wb * b.holdout,
        texture=_summed_texture(a, b, wa, wb),
        normal_map=a.normal_map if a.normal_map is not None else b.normal_map,
        bump=a.bump if a.bump is not None else b.bump,
        roughness_texture=_stronger(a.roughness_texture, b.roughness_texture, spec_a, spec_b),
        alpha_texture=a.alpha_texture if a.alpha_texture is not None else b.alpha_texture,
        emission_texture=glow.emission_texture,
        emission_mean=glow.emission_mean,
        glossy_tint_mean=_tinted_metal(a, b),
        glossy_rise=wa * a.glossy_rise + wb * b.glossy_rise,
        mirror_rise=wa * a.mirror_rise + wb * b.mirror_rise,
        specular_rise=wa * a.specular_rise + wb * b.specular_rise,
        diffuse_rise=wa * a.diffuse_rise + wb * b.diffuse_rise,
        emission_rise=wa * a.emission_rise + wb * b.emission_rise,
        grazing_eta=(
            (dielectric_a * a.grazing_eta + dielectric_b * b.grazing_eta)
            / (dielectric_a + dielectric_b)
            if dielectric_a + dielectric_b > 0.0
            else 1.0
        ),
        grazing_dielectric=_share(dielectric_a + dielectric_b, rise_a + rise_b),
        grazing_shininess=_rough_rise_exponent(a, b, wa, wb),
    )


def _summed_texture(a: Closure, b: Closure, wa: float, wb: float) -> TextureRef | None:
    """The texture of wa*a + wb*b: a textured metal's where its tint is kept
    (:func:`_tinted_metal`), else the diffuse parts' (:func:`diffuse_texture`): a metal's
    texture is its reflectance, not a diffuse colour, and tints nothing in other sums."""
    if _tinted_metal(a, b) is not None:
        return a.texture if a.glossy_tint_mean is not None else b.texture
    diffuse_a, diffuse_b = (
        replace(c, texture=None) if c.glossy_tint_mean is not None else c for c in (a, b)
    )
    return diffuse_texture(diffuse_a, diffuse_b, wa, wb)


def _tinted_metal(a: Closure, b: Closure) -> np.ndarray | None:
    """A textured metal's tint mean (Closure.glossy_tint_mean) kept through a sum with a
    part that reflects nothing and has no texture (an emission, a transparent or holdout
    share); other sums tint their diffuse part only."""
    for metal, other in ((a, b), (b, a)):
        reflects = np.any(other.diffuse) or np.any(other.specular) or np.any(other.mirror)
        if metal.glossy_tint_mean is not None and other.texture is None and not reflects:
            return metal.glossy_tint_mean
    return None


def _rough_rise_exponent(a: Closure, b: Closure, wa: float, wb: float) -> float:
    """The exponent whose damping the mix's world light and diffuse follow: weighed by the
    rise of each part's world light and diffuse (a mirror's rise is its own, undamped)."""
    rough_a = wa * luminance(np.abs(a.glossy_rise - a.mirror_rise) + np.abs(a.diffuse_rise))
    rough_b = wb * luminance(np.abs(b.glossy_rise - b.mirror_rise) + np.abs(b.diffuse_rise))
    if rough_a + rough_b <= 0.0:
        return max(a.grazing_shininess, b.grazing_shininess)
    return (rough_a * a.grazing_shininess + rough_b * b.grazing_shininess) / (rough_a + rough_b)


def _rise_weight(closure: Closure) -> float:
    """How much of a closure changes toward grazing views (by luminance), to weigh the
    shapes of two mixed rises."""
    return luminance(np.abs(closure.glossy_rise)) + luminance(np.abs(closure.diffuse_rise))


def _share(part: float, whole: float) -> float:
    return float(np.clip(part / whole, 0.0, 1.0)) if whole > 0.0 else 0.0


def _textured_glow(a: Closure, b: Closure, wa: float, wb: float) -> Closure:
    """Of two mixed closures, the one whose emission texture the mix shows: the textured
    one, or the brighter of two textured ones."""
    if a.emission_texture is None or b.emission_texture is None:
        return a if b.emission_texture is None else b
    return a if wa * luminance(a.emission) >= wb * luminance(b.emission) else b


def _stronger(a, b, weight_a: float, weight_b: float):
    """Of ``a`` and ``b`` (either may be None), the set one of the larger positive weight;
    None when no set one has weight (a part mixed in at 0 gives it nothing)."""
    candidates = [
        (w, ref) for w, ref in ((weight_a, a), (weight_b, b)) if ref is not None and w > 0
    ]
    return max(candidates, key=lambda pair: pair[0])[1] if candidates else None


def diffuse_texture(a: Closure, b: Closure, wa: float = 1.0, wb: float = 1.0) -> TextureRef | None:
    """The texture of wa*a + wb*b: the textured part's, or the one with more diffuse light
    when both are textured (one texture tints the whole diffuse part of a material)."""
    if a.texture is None or b.texture is None:
        return a.texture if b.texture is None else b.texture
    return a.texture if wa * luminance(a.diffuse) >= wb * luminance(b.diffuse) else b.texture


def mixes_textures(a: Closure, b: Closure, wa: float = 1.0, wb: float = 1.0) -> bool:
    """Whether wa*a + wb*b mixes diffuse parts of different tints (one of them textured),
    which one texture over the whole diffuse part only approximates."""
    both_diffuse = wa * luminance(a.diffuse) > 0.0 and wb * luminance(b.diffuse) > 0.0
    keys = {None if c.texture is None else c.texture.key for c in (a, b)}
    return both_diffuse and len(keys) > 1


def _mirrored_share(closure: Closure) -> float:
    """The share of the highlight lobe's albedo in lobes that also trace mirror rays (by
    luminance): all of a smooth lobe, half of an even mix of a smooth and a rough one."""
    return _share(luminance(closure.mirrored), luminance(closure.glossy_albedo))


def to_row(closure: Closure, name: str) -> dict:
    """The tracer's materials row for a closure.

    The tracer applies ``alpha`` to Ka, Kd and Kr, so they are stored divided by the
    opacity; it applies the Blinn-Phong highlight Ks and the emission Le unscaled, so they
    are the effective weights.
    Ambient Ka = (Kd + the highlight lobe's albedo) / alpha (a uniform world's light on both
    lobes) unless the lobe traces mirror rays, which see the world themselves.
    """
    alpha = float(np.clip(closure.opacity, 0.0, 1.0))
    scale = 1.0 / alpha if alpha > 1e-6 else 0.0
    kd, ks = closure.diffuse * scale, closure.specular
    mirror = np.clip(closure.mirror * scale, 0.0, 1.0)
    kd_rise = closure.diffuse_rise * scale
    ka_glossy = np.maximum(closure.glossy_albedo - closure.mirrored, 0.0) * scale
    ka_glossy_rise = (closure.glossy_rise - closure.mirror_rise) * scale
    ka = kd + ka_glossy
    ka_rise = kd_rise + ka_glossy_rise
    refracts = closure.refract >= closure.cutout and closure.refract > 0.0
    passing = closure.refract + closure.cutout
    clear = passing > 1e-6 and alpha < 1.0
    transmission = closure.transmitted / passing if clear else np.ones(3)
    reflection = closure.refract_reflection / closure.refract if refracts else np.ones(3)
    return {
        "name": name,
        "ka": tuple(ka.tolist()),
        "kd": tuple(kd.tolist()),
        "ks": tuple(ks.tolist()),
        "shininess": float(closure.shininess),
        "mirror": tuple(mirror.tolist()),
        "alpha": alpha,
        "ior": float(closure.ior) if refracts else 1.0,
        "fresnel": int(closure.fresnel if refracts else FresnelMode.CONSTANT),
        "emission": tuple(closure.emission.tolist()),
        "holdout": float(np.clip(closure.holdout, 0.0, 1.0)),
        "transmission": tuple(np.maximum(transmission, 0.0).tolist()),
        "reflection_tint": tuple(np.maximum(reflection, 0.0).tolist()),
        "texture": closure.texture,
        "normal_texture": None if closure.normal_map is None else closure.normal_map.texture,
        "normal_strength": 1.0 if closure.normal_map is None else closure.normal_map.strength,
        "bump_texture": None if closure.bump is None else closure.bump.texture,
        "bump_strength": 1.0 if closure.bump is None else closure.bump.strength,
        "bump_distance": 1.0 if closure.bump is None else closure.bump.distance,
        "roughness_texture": closure.roughness_texture,
        "alpha_texture": closure.alpha_texture,
        "emission_texture": closure.emission_texture,
        "mix": None if closure.mix is None else closure.mix[:2],  # the shaders mixed
        "mix_texture": None if closure.mix is None else closure.mix[2],
        "emission_mean": tuple(np.asarray(closure.emission_mean, np.float64).tolist()),
        "glossy_tint_mean": (
            (0.0, 0.0, 0.0)
            if closure.glossy_tint_mean is None
            else tuple(np.asarray(closure.glossy_tint_mean, np.float64).tolist())
        ),
        # The share of the highlight that is the glint of what the mirror ray traces.
        "mirrored_highlight": _mirrored_share(closure) if mirror.max() > 0.0 else 0.0,
        "mirrored_width": float(closure.mirrored_width),
        "mirror_glinted": _share(luminance(closure.mirrored), luminance(closure.mirror)),
        "mirror_rise": tuple(np.clip(closure.mirror_rise * scale, -mirror, 1.0 - mirror).tolist()),
        "ks_rise": tuple(closure.specular_rise.tolist()),
        "ka_rise": tuple(ka_rise.tolist()),
        "ka_glossy": tuple(ka_glossy.tolist()),
        "ka_glossy_shininess": float(closure.rough_shininess),
        "ka_glossy_rise": tuple(ka_glossy_rise.tolist()),
        "kd_rise": tuple(kd_rise.tolist()),
        "emission_rise": tuple(closure.emission_rise.tolist()),
        "grazing_eta": float(closure.grazing_eta),
        "grazing_dielectric": float(closure.grazing_dielectric),
        "grazing_shininess": float(closure.grazing_shininess),
    }
