"""Result records on disk, read without pandas (so that light commands and the plan can read them).

A result record is `<run>/result.json`, written by `wl evaluate --out` or `wl evolve`:

    {"kind": "evaluate" | "evolve", "format": 2, "method": ...,
     "summary": {the fields of `wl evaluate --json`},   # the held-out score for evolve
     "search_best": float | null, "config": {...}, "provenance": {...}}

Records of another format, or damaged ones, are named and skipped, never mixed in. When a
method has several records in one world, the newest (by its `created` stamp) is used. A value a
record could not measure is null (never NaN, which is not JSON): a record with no score is
skipped with that reason; a null interval (`ci95`) or rate is shown as missing.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

RESULT_FORMAT = 2  # 2: records name their world and carry the breakdown
RESULT_FILE = "result.json"
REQUIRED = ("kind", "format", "method", "summary", "created")
SUMMARY_REQUIRED = (
    "score_per_100",
    "ci95",
    "memory",
    "updates_learning",
    "updates_exploiting",
    "win_share",
    "leader_switch_rate",
)


@dataclass
class Loaded:
    """Records found, by method, and the folders skipped with the reason."""

    records: dict[str, dict] = field(default_factory=dict)
    skipped: list[tuple[str, str]] = field(default_factory=list)


DEFAULT_WORLD = "default"


def record_world(rec: dict) -> str:
    """The world a record was made in: its preset's name or file (records before presets: default)."""
    return str((rec.get("config") or {}).get("world_name") or DEFAULT_WORLD)


def same_world(a: str, b: str) -> bool:
    """The same preset name, or the same world file (paths compared resolved)."""
    if a == b:
        return True
    is_file = [x.endswith(".toml") or "/" in x for x in (a, b)]
    return all(is_file) and Path(a).resolve() == Path(b).resolve()


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _check_score(summary: dict) -> None:
    """A record's score must be a finite number, its interval a pair of them or null; else ValueError."""
    score, ci = summary["score_per_100"], summary["ci95"]
    if not _number(score):
        raise ValueError(f"summary score_per_100 is {json.dumps(score)}: no score to compare")
    if ci is not None and not (isinstance(ci, list) and len(ci) == 2 and all(x is None or _number(x) for x in ci)):
        raise ValueError(f"summary ci95 is {json.dumps(ci)}: not an interval (two numbers, or null)")


def load_records(roots, world: str = DEFAULT_WORLD) -> Loaded:
    """Every result record below `roots` (a folder or several) made in `world`; the newest per method."""
    by_world = load_by_world(roots)
    out = by_world.get(world, Loaded())
    out.skipped = by_world[""].skipped
    return out


def load_by_world(roots) -> dict[str, Loaded]:
    """Records below `roots`, grouped by world; key "" holds only the folders skipped, with why."""
    roots = [roots] if isinstance(roots, (str, Path)) else list(roots)
    groups: dict[str, Loaded] = {"": Loaded()}
    for root in roots:
        for world, loaded in _load_root(root).items():
            group = groups.setdefault(world, Loaded())
            group.skipped += loaded.skipped
            for name, rec in loaded.records.items():
                old = group.records.get(name)
                if old is None or rec["created"] > old["created"]:
                    group.records[name] = rec
    return groups


def _load_root(root: str | Path) -> dict[str, Loaded]:
    groups: dict[str, Loaded] = {"": Loaded()}
    out = groups[""]
    for path in sorted(Path(root).rglob(RESULT_FILE)):
        try:
            rec = json.loads(path.read_text())
            missing = [k for k in REQUIRED if k not in rec]
            if missing:
                raise ValueError(f"no {missing[0]!r}")
            if rec["format"] != RESULT_FORMAT:
                raise ValueError(f"written by another version of wl (format {rec['format']}, this is {RESULT_FORMAT})")
            gone = [k for k in SUMMARY_REQUIRED if k not in rec["summary"]]
            if gone:
                raise ValueError(f"summary has no {gone[0]!r}")
            _check_score(rec["summary"])
        except (OSError, ValueError, TypeError) as err:
            out.skipped.append((str(path.parent), str(err)))
            continue
        rec["_folder"] = str(path.parent)
        group = groups.setdefault(record_world(rec), Loaded())
        old = group.records.get(rec["method"])
        if old is None or rec["created"] > old["created"]:
            group.records[rec["method"]] = rec
    return groups
