"""Optional physical effects as plug-ins (see :mod:`aerowarp.effects.base` and ``docs/effects.md``)."""

from .apply import apply_effects, scene_effects
from .base import (REGIMES, TEST_DESIGNS, Effect, EffectsSection, get_effect, list_effects, load_plugin,
                   register_effect, unregister_effect)

__all__ = ["REGIMES", "TEST_DESIGNS", "Effect", "EffectsSection", "apply_effects", "get_effect", "list_effects",
           "load_plugin", "register_effect", "scene_effects", "unregister_effect"]
