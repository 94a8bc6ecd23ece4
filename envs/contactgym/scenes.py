"""Scene files (``models/scenes/*.toml``) and their per-episode draws.

A scene file holds the static world (floor, walls, tables, armchairs, bars; the
format is the Rust ``contactgym_sim::scene``) and, in an ``[episode]`` table, the
scenario's other per-episode quantities (a push's force, a swing's frequency).
A value written as a range ``{ min = .., max = .. }`` is drawn each episode.

The environments name the ranges they draw by dotted keys (``"wall[0].distance"``,
``"episode.push_force"``), draw them from their own seeded generator, and pass the
draws to :meth:`SceneFile.instantiate`, which returns the scene with every range
fixed, as TOML text for ``Episode.reset(scene=...)``; it can leave out entries of
the arrays (``omit=["wall[1]"]``), for scenes whose objects are drawn too.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any, Iterable, Mapping

from contactgym import paths

_KEY = re.compile(r"^([a-z_]+)(?:\[(\d+)\])?\.([a-z_]+)$")


def _is_range(v: Any) -> bool:
    return isinstance(v, dict) and set(v) == {"min", "max"}


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise ValueError(f"cannot write {v!r} to a scene")


class SceneFile:
    """A parsed scene file."""

    def __init__(self, data: dict, source: str):
        self.data = data
        self.source = source

    @classmethod
    def load(cls, name_or_path: str | Path) -> "SceneFile":
        """``models/scenes/<name>.toml``, or a path; ``ValueError`` if it is not TOML."""
        path = Path(name_or_path) if str(name_or_path).endswith(".toml") else paths.scene_file(str(name_or_path))
        try:
            return cls(tomllib.loads(path.read_text()), str(path))
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"scene {path}: {e}") from None

    def _entries(self):
        """``(dotted key, table, field)`` of every scalar or range, in file order."""
        for top, value in self.data.items():
            if isinstance(value, list):
                for i, table in enumerate(value):
                    for k in table:
                        yield f"{top}[{i}].{k}", table, k
            elif isinstance(value, dict):
                for k in value:
                    yield f"{top}.{k}", value, k

    def ranges(self) -> dict[str, tuple[float, float]]:
        """Every range of the file, ``dotted key -> (min, max)``, in file order."""
        return {key: (float(t[k]["min"]), float(t[k]["max"])) for key, t, k in self._entries() if _is_range(t[k])}

    def value(self, key: str) -> Any:
        """The value at ``key`` (a fixed value, or a range's ``{"min", "max"}``)."""
        m = _KEY.match(key)
        if m is None:
            raise ValueError(f"{self.source}: {key!r} is not a key like 'wall[0].height' or 'episode.push_force'")
        top, index, field = m.groups()
        try:
            table = self.data[top][int(index)] if index is not None else self.data[top]
            return table[field]
        except (KeyError, IndexError, TypeError):
            raise ValueError(f"{self.source} has no {key!r}") from None

    def instantiate(self, values: Mapping[str, float], omit: Iterable[str] = ()) -> str:
        """The scene with each range at ``values[key]`` (every range must be given, within
        its bounds), without its ``[episode]`` table and without the array entries
        ``omit`` (``"wall[1]"``: their ranges need no value), as TOML text."""
        ranges = self.ranges()
        omit = set(omit)
        entries = {f"{top}[{i}]" for top, v in self.data.items() if isinstance(v, list) for i in range(len(v))}
        if omit - entries:
            raise ValueError(f"{self.source}: cannot omit {sorted(omit - entries)} (array entries: {sorted(entries)})")
        unknown = sorted(set(values) - set(ranges))
        if unknown:
            raise ValueError(f"{self.source}: {unknown} are not ranges of the scene (ranges: {sorted(ranges)})")
        missing = [k for k in ranges if k not in values and not k.startswith("episode.") and k.split(".")[0] not in omit]
        if missing:
            raise ValueError(f"{self.source}: no value for the ranges {missing}")
        for k, x in values.items():
            lo, hi = ranges[k]
            if not (math.isfinite(x) and lo <= x <= hi):
                raise ValueError(f"{self.source}: {k} = {x} is outside [{lo}, {hi}]")
        lines: list[str] = []
        for top, value in self.data.items():
            if top == "episode":
                continue
            if isinstance(value, list):
                for i, table in enumerate(value):
                    if f"{top}[{i}]" in omit:
                        continue
                    lines.append(f"[[{top}]]")
                    lines += [f"{k} = {_toml_value(values[f'{top}[{i}].{k}'] if _is_range(v) else v)}" for k, v in table.items()]
            elif isinstance(value, dict):
                lines.append(f"[{top}]")
                lines += [f"{k} = {_toml_value(values[f'{top}.{k}'] if _is_range(v) else v)}" for k, v in value.items()]
            else:
                lines.insert(0, f"{top} = {_toml_value(value)}")
        return "\n".join(lines) + "\n"
