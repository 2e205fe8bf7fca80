"""Applying a scene's ``[effects.*]`` tables before a run.

``aerowarp.api.simulate`` calls :func:`apply_effects` once, after it has built the material and the
protocol and generated (or been given) the structure, and before it builds the DEM model:

    material, structure = apply_effects(scene, material, protocol, structure)

Effects apply in the order of the scene file; each multiplies or adds to the law terms it moves, so
two effects on the same term compose (the rate and the temperature factors multiply).
"""

from __future__ import annotations

from .base import get_effect


def scene_effects(scene) -> dict:
    """{effect name: params} of the scene's ``[effects]`` section (empty when it has none)."""
    section = scene.get("effects") if scene is not None else None
    return dict(section or {})


def apply_effects(scene, material, protocol, structure):
    """(material', structure') after every effect of ``scene`` at the test conditions in ``protocol``.

    An effect at its null strength returns its inputs unchanged (:meth:`Effect.applied`), so a scene
    whose effects are all null runs exactly like the scene without them.
    """
    for name, params in scene_effects(scene).items():
        material, structure = get_effect(name, scene.source).applied(material, protocol, structure, params)
    return material, structure
