"""The project's targets as data, and `mandelbulb bench --check DIR`: each one against a suite's results
folder, met, missed by how far, or not measured.

A target names the suite and the measurement (its NAME.json) that measure it, a metric (METRICS: how
the number is read from a row of that file), a bound and its comparison, and the rows it holds for
(`where`: field -> value, or a tuple of values: then it holds for each, and the worst of them is the
one reported). Times are GPU timer-query medians; a row without a trusted GPU time is not measured
rather than read from another clock.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path

from app.measure.bench.methods import SHIPPED_SHADOW_RAYS
from app.measure.bench.child_commands import peak_memory_mib
from app.measure.bench.results_folder import MANIFEST
from app.measure.bench.suites import FOUR_K, SCENES, ZOOMS
from app.errors import UserError
from app.model import shading
from app.model.look import DEFAULT_LOOK
from app.model.params import Scene

CHECK_FILE = "targets.md"

#: what a row lacks in files written before the field existed
#: (an animate row without `flight` is the short flight's: results from before the long one was measured)
ROW_DEFAULTS = {"look": "thesis", "shadow_rays": "plain", "passes": "compute", "de": "auto", "flight": "short"}


@dataclass(frozen=True)
class Target:
    suite: str
    measurement: str
    metric: str
    bound: float
    comparison: str                                  # "<=" or ">="
    text: str                                        # what is asked, in words
    source: str                                      # where the target was set
    where: tuple[tuple[str, object], ...] = ()

    def met(self, value: float) -> bool:
        return value <= self.bound if self.comparison == "<=" else value >= self.bound

    def factor(self, value: float) -> float:
        """How far the value is from the bound, as a factor >= 1 when missed."""
        if self.comparison == "<=":
            return value / self.bound
        return self.bound / value if value > 0 else float("inf")


def _rows(data: dict) -> list[dict]:
    rows = data.get("configurations", data.get("rows", []))
    return list(rows.values()) if isinstance(rows, dict) else list(rows)


def _value(row: dict, key: str):
    if key == "method":
        return str(row.get("method", "")).split("/")[0]
    return row.get(key, ROW_DEFAULTS.get(key))


def _matching(data: dict, where: dict) -> dict | None:
    return next((r for r in _rows(data) if all(_value(r, k) == v for k, v in where.items())), None)


def _gpu_ms(row: dict) -> float | None:
    t = row.get("total_ms") or {}
    return t.get("median") if t.get("n") else None


def _classic(data: dict, row: dict) -> dict | None:
    """The classic row of the same scene, look, shadows and build as `row`."""
    keys = ("scene", "look", "shadows", "passes", "de", "shadow_rays")
    return next((r for r in _rows(data) if _value(r, "method") == "classic"
                 and all(_value(r, k) == _value(row, k) for k in keys)), None)


def _speedup(data, row):
    pct = row.get("speedup_vs_classic_gpu_pct")
    return None if pct is None else 1.0 + pct / 100.0


def _de_vs_classic(data, row):
    c = _classic(data, row)
    return row["de_per_pixel"]["total"] / c["de_per_pixel"]["total"] if c else None


def _flip_vs_classic(data, row):
    return (row.get("error_vs_classic") or {}).get("flip")


def _ceiling_fraction(data, row):
    return (row.get("ceiling_fraction") or {}).get("ceiling")


class AtLeast(float):
    """A number known only from below: a command stopped before it finished took at least its
    seconds and peaked at least at its memory so far."""


def _of_command(row: dict, value: float | None):
    if value is None or (row.get("rc") != 0 and not row.get("stopped")):
        return None                   # a command that failed measured nothing
    return AtLeast(value) if row.get("stopped") else value


def _rss_gib(data, row):
    mib = peak_memory_mib(row)
    return _of_command(row, None if mib is None else mib / 1024.0)


def _seconds(data, row):
    return _of_command(row, row.get("seconds"))


def _watertight(data, row):
    """1 or 0 for a command that finished and said, else None."""
    if row.get("rc") != 0 or row.get("watertight") is None:
        return None
    return 1.0 if row["watertight"] else 0.0


def _ceiling_iterations(data, row):
    return row.get("saturated_iterations")


#: metric -> (read(data, row) -> number or None, unit, format, scale for display)
METRICS = {
    "gpu_ms": (lambda data, row: _gpu_ms(row), "ms", ".3f", 1.0),
    "speedup_vs_classic": (_speedup, "x classic's speed", ".2f", 1.0),
    "de_vs_classic": (_de_vs_classic, "x classic's DE/px", ".2f", 1.0),
    "flip_vs_classic": (_flip_vs_classic, "FLIP", ".4f", 1.0),
    "ceiling_fraction": (_ceiling_fraction, "% of the ceiling", ".0f", 100.0),
    "shadow_de_vs_plain": (lambda data, row: row.get("shadow_de_vs_plain"), "x plain shadow rays' DE/px", ".2f", 1.0),
    "reuse_floor": (lambda data, row: (row.get("floor") or {}).get(REUSE_K), "x plain shadow rays' DE (floor)",
                    ".3f", 1.0),
    "ceiling_iterations": (_ceiling_iterations, "G iterations/s", ".1f", 1e-9),
    "de_p99": (lambda data, row: row.get("p99"), "p99 relative error", ".1e", 1.0),
    "fps": (lambda data, row: row.get("fps") if row.get("frames") else None, "fps", ".1f", 1.0),
    "seconds": (_seconds, "s", ".1f", 1.0),
    "rss_gib": (_rss_gib, "GiB", ".2f", 1.0),
    "watertight": (_watertight, "(1: watertight)", ".0f", 1.0),
}

#: issue 26's frame budgets: 500 fps first, then 1000 fps; 60 fps for the deep zooms
ISSUE_26 = "issue 26"
ISSUE_25 = "issue 25"
ISSUE_10 = "issue 10"
ISSUE_27 = "issue 27"
#: the shadow-reuse floor the flight target reads: delta = half a pixel footprint, about the distance
#: from a hit point to the nearest of the previous frame's (app/measure/bench/shadow_reuse.py)
REUSE_K = "0.5"
CEILING_WHEN_SET = 163e9   # the probe's saturated iterations per second on an H100 when issue 26 was filed

def shipped_rays(width: int, height: int) -> str:
    """The shadow rays the shipped default marches in a frame of this size (a row records the one it ran)."""
    return shading.shadow_rays_of(Scene(width=width, height=height, shadow_rays=SHIPPED_SHADOW_RAYS))


_SHIPPED_4K = (("scene", SCENES), ("method", "accel3"), ("look", DEFAULT_LOOK), ("shadow_rays", shipped_rays(*FOUR_K)))
_THESIS_960 = (("scene", SCENES), ("look", "thesis"), ("passes", "compute"))

TARGETS = (
    Target("4k", "4k", "gpu_ms", 2.0, "<=", "3840 x 2160 with shadows, accel3, default look: 500 fps (2 ms) in every "
           "scene, first", ISSUE_26, _SHIPPED_4K),
    Target("4k", "4k", "gpu_ms", 1.0, "<=", "3840 x 2160 with shadows, accel3, default look: 1000 fps (1 ms) in "
           "every scene", ISSUE_26, _SHIPPED_4K),
    Target("deep-zoom", "deep-zoom", "gpu_ms", 1000.0 / 60.0, "<=", "zoom-6, zoom-9 and zoom-12 at 3840 x 2160 in "
           "double with shadows: 60 fps (16.7 ms)", ISSUE_26, (("scene", ZOOMS), ("method", "accel3"))),
    Target("ceiling", "ceiling", "ceiling_iterations", 2.5 * CEILING_WHEN_SET, ">=", "the DE probe's saturated "
           f"iterations per second, trig-free DE in float: 2.5x {CEILING_WHEN_SET / 1e9:.0f} G/s (an H100's when the "
           "target was set)", ISSUE_26, (("key", "auto"),)),
    Target("ceiling", "de-accuracy", "de_p99", 2e-4, "<=", "the shipped DE's p99 relative error against the float64 "
           "DE at the same float32 points outside the surface", ISSUE_26, (("shipped", True),)),
    Target("counts", "counts-960", "shadow_de_vs_plain", 0.5, "<=", "shadow DE evaluations per pixel of the shipped "
           "shadow rays, 0.5x plain shadow rays', single frame, accel3, default look, every scene", ISSUE_26,
           (("scene", SCENES), ("method", "accel3"), ("look", DEFAULT_LOOK), ("shadows", True),
            ("shadow_rays", shipped_rays(960, 960)))),
    Target("counts", "counts-4k", "shadow_de_vs_plain", 0.5, "<=", "shadow DE evaluations per pixel of the shipped "
           "shadow rays at 3840 x 2160, 0.5x plain shadow rays', single frame, accel3, default look, every scene",
           ISSUE_26, (("scene", SCENES), ("method", "accel3"), ("look", DEFAULT_LOOK), ("shadows", True),
                      ("shadow_rays", shipped_rays(*FOUR_K)))),
    Target("counts", "shadow-reuse", "reuse_floor", 0.2, "<=", "shadow DE evaluations per frame in a flight with "
           "the light fixed, 0.2x plain shadow rays': the floor of any certified reuse of cached rays half a pixel "
           "footprint away, the default look's penumbra known to 1/255 (met: not ruled out; missed: out of reach), "
           "accel3, default look, every scene, at the "
           "footprints of 960 x 960, 1920 x 1080 and 3840 x 2160", ISSUE_26,
           (("scene", SCENES), ("method", "accel3"), ("look", DEFAULT_LOOK),
            ("footprint", ("960x960", "1920x1080", "3840x2160")))),
    Target("table-960", "defaults-960", "flip_vs_classic", 0.01, "<=", "accel3 against classic at the shipped "
           "defaults (default look, shadows on): FLIP in every scene", ISSUE_26,
           (("scene", SCENES), ("method", "accel3"), ("look", DEFAULT_LOOK))),
    Target("flight", "animate", "fps", 240.0, ">=", "`animate` of the flight at 1920 x 1080 to PNG frames: 240 fps",
           ISSUE_25, (("flight", "short"), ("output", "png"))),
    Target("flight", "animate", "fps", 120.0, ">=", "`animate` of the flight at 1920 x 1080 to mp4, render, "
           "read-back and encode: 120 fps", ISSUE_25, (("flight", "short"), ("output", "video"))),
    Target("poster", "poster", "seconds", 60.0, "<=", "a 16384 x 16384 poster with 16 samples: 60 s", ISSUE_25,
           (("scene", "front"),)),
    Target("poster", "poster", "rss_gib", 2.0, "<=", "a 16384 x 16384 poster with 16 samples: 2 GiB resident "
           "memory", ISSUE_25, (("scene", "front"),)),
    Target("mesh", "mesh-1024", "seconds", 60.0, "<=", "`mandelbulb mesh` of front at 1024^3 to STL: 60 s", ISSUE_27,
           (("scene", "front"),)),
    Target("mesh", "mesh-1024", "rss_gib", 4.0, "<=", "`mandelbulb mesh` of front at 1024^3 to STL: 4 GiB resident "
           "memory", ISSUE_27, (("scene", "front"),)),
    Target("mesh", "mesh-2048", "rss_gib", 4.0, "<=", "`mandelbulb mesh` of front at 2048^3 to STL completes, its "
           "memory not grown with N^3: 4 GiB resident memory, as at 1024^3", ISSUE_27, (("scene", "front"),)),
    Target("mesh", "mesh-2048", "watertight", 1.0, ">=", "`mandelbulb mesh` of front at 2048^3 to STL: watertight",
           ISSUE_27, (("scene", "front"),)),
    Target("table-960", "table-960", "speedup_vs_classic", 2.5, ">=", "960 x 960 without shadows, thesis look: "
           "accel3 2.5x as fast as classic in every scene", ISSUE_10,
           _THESIS_960 + (("method", "accel3"), ("shadows", False))),
    Target("table-960", "table-960", "speedup_vs_classic", 2.0, ">=", "960 x 960 with shadows, thesis look: accel3 "
           "2x as fast as classic in every scene", ISSUE_10, _THESIS_960 + (("method", "accel3"), ("shadows", True))),
    Target("table-960", "table-960", "de_vs_classic", 0.4, "<=", "960 x 960 without shadows: accel3's DE/px 0.4x "
           "classic's in every scene", ISSUE_10, _THESIS_960 + (("method", "accel3"), ("shadows", False))),
    Target("table-960", "table-960", "de_vs_classic", 0.5, "<=", "960 x 960 with shadows: accel3's DE/px 0.5x "
           "classic's in every scene", ISSUE_10, _THESIS_960 + (("method", "accel3"), ("shadows", True))),
    Target("table-960", "table-960", "ceiling_fraction", 0.5, ">=", "960 x 960: a frame's iterations per second "
           "50 % of the ceiling, classic and accel3, shadows on and off", ISSUE_10,
           _THESIS_960 + (("method", ("classic", "accel3")), ("shadows", (False, True)))),
)


def _candidates(target: Target) -> list[dict]:
    """Every row selection the target holds for: the product of its tuple-valued fields."""
    keys = [k for k, _ in target.where]
    values = [v if isinstance(v, tuple) else (v,) for _, v in target.where]
    return [dict(zip(keys, combo)) for combo in itertools.product(*values)]


def _read(data: dict, where: dict, metric: str):
    """The metric's number for the row `where` selects (a ceiling's `key`: its DE build), or None."""
    read = METRICS[metric][0]
    if "key" in where:
        probe = (data.get("ceiling") or {}).get(where["key"])
        return read(data, probe) if probe else None
    row = _matching(data, where)
    return read(data, row) if row is not None else None


def evaluate(target: Target, folder: Path) -> dict:
    """{"value": the worst number over the rows it holds for (None: not measured), "where": that row's
    selection, "measured": how many of them had a number, "of": how many it holds for, "met": bool or
    None}."""
    path = folder / f"{target.measurement}.json"
    selections = _candidates(target)
    result = {"value": None, "where": None, "measured": 0, "of": len(selections), "met": None}
    if not path.exists():
        return result
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return result
    values = [(v, w) for w in selections if isinstance(v := _read(data, w, target.metric), (int, float))
              and not _inconclusive(target, v)]
    if not values:
        return result
    worst = max(values, key=lambda vw: target.factor(vw[0]))
    result.update(value=worst[0], where=worst[1], measured=len(values), met=all(target.met(v) for v, _ in values),
                  incomplete=data.get("complete") is False)
    return result


def _inconclusive(target: Target, value: float) -> bool:
    """A lower bound says nothing where it is on the bound's good side of an upper bound (or short
    of a lower one)."""
    return isinstance(value, AtLeast) and (value <= target.bound if target.comparison == "<=" else
                                           value < target.bound)


def _number(target: Target, value: float) -> str:
    _, unit, fmt, scale = METRICS[target.metric]
    return f"{'at least ' if isinstance(value, AtLeast) else ''}{value * scale:{fmt}} {unit}"


def bound_text(target: Target) -> str:
    """The bound as the check prints it: `<= 2.000 ms`."""
    return f"{target.comparison} {_number(target, target.bound)}"


def describe(target: Target, result: dict) -> tuple[str, str]:
    """(what was measured, the verdict: met, missed by how far, or not measured)."""
    if result["value"] is None:
        return "-", "not measured"
    varying = [k for k, v in target.where if isinstance(v, tuple)]
    at = ", ".join(str(result["where"][k]) for k in varying)
    measured = (f"{'worst: ' if result['of'] > 1 else ''}{_number(target, result['value'])}"
                + (f" ({at})" if at else "")
                + (f", {result['measured']} of {result['of']} measured" if result["measured"] < result["of"] else "")
                + (" (an incomplete run)" if result.get("incomplete") else ""))
    if result["met"]:
        return measured, "met"
    at_least = "at least " if isinstance(result["value"], AtLeast) else ""
    return measured, f"missed by {at_least}{target.factor(result['value']):.2f}x"


def check(folder: Path) -> str:
    """The targets against a results folder, as a markdown table with a line on the folder first."""
    if not folder.is_dir():
        raise UserError(f"no results folder {str(folder)!r}")
    try:
        manifest = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError):
        manifest = {}
    about = ", ".join(f"{k} {manifest[k]}" for k in ("suite", "gpu", "commit", "date") if manifest.get(k))
    lines = [f"Targets against {folder}" + (f" ({about})" if about else "") + ": GPU timer-query medians; "
             "where a target holds for several rows, its worst row", "",
             "| target | bound | source | suite: measurement | measured | verdict |", "|---|---|---|---|---|---|"]
    for t in TARGETS:
        measured, verdict = describe(t, evaluate(t, folder))
        lines.append(f"| {t.text} | {bound_text(t)} | {t.source} | {t.suite}: {t.measurement} "
                     f"| {measured} | {verdict} |")
    return "\n".join(lines)
