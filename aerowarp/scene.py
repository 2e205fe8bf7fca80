"""Scene files: one TOML file describes a whole virtual experiment.

Sections: ``[structure]`` (the DLCA generator), and the sections the DEM and the protocols add
(``[material]``, ``[protocol]``, ``[effects]``, ...). ``base = "other.toml"`` inherits another
scene's tables, so a preset states only what it changes. Every value is SI; every unknown key is an
error that names the file and the field. ``--flag`` overrides from the CLI are dotted paths
(``structure.particles``) applied to the raw table before validation, so they are checked the
same way.
"""

from __future__ import annotations

import copy
import dataclasses
import tomllib
from pathlib import Path
from typing import Any, Mapping

from .config import from_table
from .errors import InputError
from .fit.params import SweepParams
from .structure.params import DLCAParams
from .dem.params import Material
from .protocols.params import ProtocolParams
from .effects.base import EffectsSection


def section_types() -> dict[str, type]:
    """The scene's known sections and the dataclass each is read into."""
    return {"structure": DLCAParams, "material": Material, "protocol": ProtocolParams, "sweep": SweepParams,
            "effects": EffectsSection}


@dataclasses.dataclass(frozen=True)
class Scene:
    """A validated scene. ``raw`` is the TOML table it came from (after overrides)."""

    source: str
    name: str
    raw: Mapping[str, Any]
    sections: Mapping[str, Any]

    @property
    def structure(self) -> DLCAParams:
        return self.sections["structure"]

    def get(self, section: str):
        """The parsed section, or None where the scene has none."""
        return self.sections.get(section)

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Scene":
        """A new scene with dotted-path values replaced, validated like the file itself."""
        return parse_scene(apply_overrides(self.raw, overrides, self.source), self.source)


def apply_overrides(raw: Mapping[str, Any], overrides: Mapping[str, Any], source: str) -> dict:
    """Set ``section.key`` (or ``section.sub.key``) values in a copy of a raw scene table."""
    table = copy.deepcopy(dict(raw))
    for dotted, value in overrides.items():
        if value is None:
            continue
        parts = dotted.split(".")
        if len(parts) < 2:
            raise InputError(source, dotted, "is not a section.key path", "write it as section.key, e.g. structure.seed")
        node = table
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise InputError(source, dotted, f"'{part}' is not a table", "override a key inside a table")
        node[parts[-1]] = value
    return table


def parse_set(items: list[str] | None) -> dict:
    """``--set section.key=VALUE`` flags as overrides; VALUE is a TOML value (number, "string", [list], true)."""
    overrides = {}
    for item in items or []:
        path, sep, text = item.partition("=")
        if not sep or not path.strip():
            raise InputError("--set", item, "is not section.key=VALUE", "write e.g. --set structure.particles=300")
        try:
            overrides[path.strip()] = tomllib.loads(f"value = {text.strip()}")["value"]
        except tomllib.TOMLDecodeError:
            overrides[path.strip()] = text.strip()
    return overrides


def parse_scene(raw: Mapping[str, Any], source: str) -> Scene:
    """Validate a raw scene table into a :class:`Scene`."""
    types_ = section_types()
    name = raw.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise InputError(source, "name", f"expected a string, got {name!r}", 'write name = "my scene"')
    unknown = sorted(set(raw) - set(types_) - {"name", "description"})
    if unknown:
        raise InputError(source, unknown[0], "is not a known section",
                         f"remove it, or use one of: {', '.join(sorted(types_))}")
    sections = {}
    for key, cls in types_.items():
        if key in raw or key == "structure":
            table = raw.get(key, {})
            if not isinstance(table, Mapping):
                raise InputError(source, key, "must be a table", f"write it as [{key}]")
            parse = getattr(cls, "from_scene_table", None)  # a table of tables, e.g. [effects.*]
            sections[key] = parse(table, source, key) if parse else from_table(cls, table, source, key)
    return Scene(source=source, name=name, raw=dict(raw), sections=sections)


def merge_tables(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict:
    """``override`` laid over ``base``: tables merge key by key, any other value replaces."""
    merged = copy.deepcopy(dict(base))
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge_tables(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def read_scene_table(path: Path, _chain: tuple[Path, ...] = ()) -> dict:
    """The raw TOML table of a scene file, with its ``base = "other.toml"`` (relative to the file)
    resolved: the base's tables, with this file's values laid over them. ``name`` and
    ``description`` are never inherited."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise InputError(source, None, "scene file not found", "check the path")
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise InputError(source, None, f"is not valid TOML ({error})", "fix the syntax at the line shown") from error
    base = raw.pop("base", None)
    if base is None:
        return raw
    if not isinstance(base, str):
        raise InputError(source, "base", f"expected a file name, got {base!r}", 'write base = "thesis_compression.toml"')
    base_path = (path.parent / base).resolve()
    if base_path in _chain + (path.resolve(),):
        raise InputError(source, "base", f"'{base}' leads back to this file", "remove the circular base")
    inherited = read_scene_table(base_path, _chain + (path.resolve(),))
    for key in ("name", "description"):
        inherited.pop(key, None)
    return merge_tables(inherited, raw)


def load_scene(path: Path | str, overrides: Mapping[str, Any] | None = None) -> Scene:
    """Read and validate a scene file (its ``base`` resolved), with optional dotted-path overrides."""
    raw = read_scene_table(Path(path))
    if overrides:
        raw = apply_overrides(raw, overrides, str(path))
    return parse_scene(raw, str(path))
