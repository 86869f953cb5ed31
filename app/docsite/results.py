"""Results pages from bench/results/: one page per run folder (its manifest, plots drawn from its bench
JSONs, the tables of its own .md files) and an index of the runs.

A run folder is bench/results/<YYYY-MM-DD>-<gpu>[-<n>]/ with a manifest.json
    {"suite", "date", "commit", "gpu" (GL_RENDERER), "driver" (GL_VERSION), "command",
     "files": {"name": "what it holds"}, "note" (optional)}
and the files beside it. A bench JSON (`"mandelbulb_bench": 1`) of mode "sweep" is drawn as time
against error with its Pareto front (app/measure/bench/plot.py, the plot `bench --sweep` draws);
one of mode "table" as GPU ms per pass per configuration, and, where it holds "ceiling", as each
configuration's share of the ceiling."""

from __future__ import annotations

import dataclasses
import json
import re
import tempfile
from pathlib import Path

from app.docsite.reference import ROOT, _cell
from app.model.look import DEFAULT_LOOK

RESULTS = ROOT / "bench" / "results"

MANIFEST_KEYS = ("suite", "date", "commit", "gpu", "driver", "command", "files")


class ResultsError(ValueError):
    """A run folder the pages cannot be made from (named in the message)."""


@dataclasses.dataclass(frozen=True)
class Run:
    name: str
    path: Path
    manifest: dict

    @property
    def files(self) -> list[str]:
        """The manifest's files in its order, then any other file of the folder."""
        listed = list(self.manifest["files"])
        others = sorted(p.relative_to(self.path).as_posix() for p in self.path.rglob("*")
                        if p.is_file() and p.name != "manifest.json")
        return listed + [f for f in others if f not in listed]

    @property
    def title(self) -> str:
        return f"{self.name}: {self.manifest['gpu'].split('/')[0]}"


def load_run(path: Path) -> Run:
    manifest_path = path / "manifest.json"
    if not manifest_path.is_file():
        raise ResultsError(f"{path}: no manifest.json")
    try:
        m = json.loads(manifest_path.read_text())
    except json.JSONDecodeError as e:
        raise ResultsError(f"{manifest_path}: not JSON ({e})") from None
    missing = [k for k in MANIFEST_KEYS if k not in m]
    if missing:
        raise ResultsError(f"{manifest_path}: missing {', '.join(missing)}")
    absent = [f for f in m["files"] if not (path / f).is_file()]
    if absent:
        raise ResultsError(f"{manifest_path}: names {', '.join(absent)}, not in the folder")
    return Run(path.name, path, m)


def load_runs(results: Path = RESULTS) -> list[Run]:
    """Every run folder: the GPUs' runs newest first, then those on Mesa's llvmpipe (counts and
    accuracy, no clock), newest first."""
    runs = [load_run(d) for d in sorted(results.iterdir()) if d.is_dir()]
    runs.sort(key=lambda r: (r.manifest["date"], r.name), reverse=True)
    return sorted(runs, key=lambda r: r.manifest["gpu"].startswith("llvmpipe"))


def _bench(data) -> str | None:
    """The mode of a bench JSON ("table" or "sweep"), else None."""
    if isinstance(data, dict) and data.get("mandelbulb_bench") == 1 and data.get("mode") in ("table", "sweep"):
        return data["mode"]
    return None


# -- plots ------------------------------------------------------------------------------------------

def _png(fig) -> bytes:
    from app.measure.bench.plot import pyplot
    plt = pyplot()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "plot.png"
        fig.savefig(path)
        plt.close(fig)
        return path.read_bytes()


def _labels(configs: list[dict]) -> list[str]:
    """One label per configuration: scene, shadows, method, and whichever of the other keys vary (where
    the method's label does not already name the value, as `accel3/compute` does). `relaxation` is a key of
    stored runs' rows only (the removed step rules of docs/what-we-tried.md)."""
    varying = [k for k in ("passes", "de", "relaxation", "shadow_rays", "precision", "ao", "exhausted", "refine_hits")
               if len({str(c.get(k)) for c in configs}) > 1]
    return [" ".join([c["scene"], "shadows" if c.get("shadows") else "no shadows", c["method"],
                      *(f"{k}={c.get(k)}" for k in varying if f"/{c.get(k)}" not in c["method"])])
            for c in configs]


def _gpu_ms(spread) -> float | None:
    return spread["median"] if spread and spread.get("n") else None


def passes_plot(data: dict, title: str) -> bytes | None:
    """GPU ms per pass of every configuration, stacked; wall ms where no GPU timer was trusted. Fragment
    and compute passes differ by up to 30x, so each pass type gets a panel with its own scale."""
    from app.measure.bench.plot import pyplot
    configs = data.get("configurations") or []
    if not configs:
        return None
    groups = {}
    for c in configs:
        groups.setdefault(c.get("passes"), []).append(c)
    keys = sorted({k for c in configs for k in (c.get("passes_ms") or {})})
    gpu = any(_gpu_ms(c.get("total_ms")) is not None for c in configs)
    plt = pyplot()
    fig, axes = plt.subplots(len(groups), 1, squeeze=False, dpi=100,
                             figsize=(8.0, 1.0 + 0.6 * len(groups) + 0.22 * len(configs)),
                             gridspec_kw={"height_ratios": [len(g) for g in groups.values()]})
    for ax, (passes, group) in zip(axes[:, 0], groups.items()):
        y = list(range(len(group)))[::-1]
        if gpu:
            left = [0.0] * len(group)
            for k in keys:
                ms = [(_gpu_ms((c.get("passes_ms") or {}).get(k)) or 0.0) for c in group]
                ax.barh(y, ms, left=left, height=0.7, label=k)
                left = [a + b for a, b in zip(left, ms)]
            ax.legend(fontsize=7, loc="lower right")
        else:
            ax.barh(y, [c["wall_ms"]["median"] for c in group], height=0.7, color="grey")
        ax.set_yticks(y, _labels(group), fontsize=7)
        ax.grid(True, axis="x", alpha=0.3)
        if len(groups) > 1:
            ax.set_title(f"{passes} passes", fontsize=8)
    axes[-1, 0].set_xlabel("GPU ms per frame (median; timer queries), by pass" if gpu
                           else "wall ms per frame (median; no trusted GPU timer on this driver)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return _png(fig)


def ceiling_plot(data: dict, title: str) -> bytes | None:
    """Each configuration's iterations (or DE evaluations) per second over the ceiling's, per point set."""
    from app.measure.bench.plot import pyplot
    configs = [c for c in data.get("configurations") or [] if c.get("ceiling_fraction")]
    kinds = sorted({k for c in configs for k, v in c["ceiling_fraction"].items() if v is not None})
    if not configs or not kinds:
        return None
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.0, 1.2 + 0.22 * len(configs) * max(1, len(kinds)) / 2), dpi=100)
    n, height = len(configs), 0.8 / len(kinds)
    for i, k in enumerate(kinds):
        ys = [(n - 1 - j) + (i - (len(kinds) - 1) / 2) * height for j in range(n)]
        ax.barh(ys, [100 * (c["ceiling_fraction"].get(k) or 0.0) for c in configs], height=height, label=k)
    ax.set_yticks(list(range(n))[::-1], _labels(configs), fontsize=7)
    ax.axvline(100, color="black", lw=0.8)
    ax.set_xlabel("% of the ceiling (the probe's rate with nothing else running), per point set")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(title, fontsize=9)
    ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    return _png(fig)


def sweep_plot(data: dict, title: str) -> bytes:
    """Time (or DE/px) against error with the Pareto front: the sweep's own plot."""
    from app.measure.bench.plot import write_plot
    sweep = _sweep(data)
    with tempfile.TemporaryDirectory() as tmp:
        path = write_plot(sweep["points"], Path(tmp) / "sweep.png", cost=sweep["cost"], error=sweep["error"],
                          title=title)
        return path.read_bytes()


def _sweep(data: dict) -> dict:
    """The sweep's points and verdict: as the run stored them, or aggregated from its configurations."""
    if data.get("sweep", {}).get("points"):
        return data["sweep"]
    from app.measure.bench.sweep import aggregate_sweep, defaults_verdict
    points = aggregate_sweep(data["configurations"], data["settings"], "flip_lighting", "time")
    return {"error": "flip_lighting", "cost": "time", "points": points, "defaults": defaults_verdict(points)}


# -- tables -----------------------------------------------------------------------------------------

def ceiling_markdown(ceiling: dict) -> str:
    """The probe's rates per DE build and point set: DE evaluations and, where counted, iterations per second."""
    rows = ["| DE build | point set | G DE/s | G iterations/s | the ceiling |", "|---|---|---|---|---|"]
    for de, probe in ceiling.items():
        for kind in ("saturated", "coherent", "divergent"):
            if probe.get(kind) is None:
                continue
            its = probe.get(f"{kind}_iterations")
            rows.append(f"| {de} | {kind} | {probe[kind] / 1e9:.1f} | {'-' if its is None else f'{its / 1e9:.1f}'} | "
                        f"{'yes' if probe.get('ceiling_kind') == kind else ''} |")
    return "\n".join(rows)


def _demote(markdown: str, by: int = 2) -> str:
    """A file's headings moved down `by` levels, so that they nest under the page's own."""
    out, fenced = [], False
    for line in markdown.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        out.append("#" * by + line if not fenced and line.startswith("#") else line)
    return "\n".join(out)


def _bench_summary(data: dict) -> str:
    w, h = (data.get("resolution") or [None, None])[:2]
    parts = [f"{data.get('mode')} mode", f"{w} x {h}" if w else None,
             f"median of {data.get('frames')} frames" if data.get("frames") else None,
             f"started {data.get('started_utc')}" if data.get("started_utc") else None,
             "**incomplete**" if data.get("complete") is False else None]
    text = ", ".join(p for p in parts if p)
    cmd = data.get("command")
    if cmd:
        text += f"; `{' '.join(cmd) if isinstance(cmd, list) else cmd}`"
    return text


def _anchor(name: str) -> str:
    """The id of a file's section on its run's page (a markdown file's link goes there)."""
    stem = name[:-3] if name.endswith(".md") else name
    return re.sub(r"[^a-z0-9]+", "-", stem.lower()).strip("-")


def raw_files(run: Run) -> list[str]:
    """The run's files that the site carries as they are (its .md files are shown on its page instead)."""
    return [f for f in run.files if not f.endswith(".md")]


def run_page(run: Run) -> tuple[str, dict[str, bytes]]:
    """The run's page (markdown, links relative to results/) and the plots it shows, by path under results/."""
    m = run.manifest
    assets: dict[str, bytes] = {}
    lines = [f"# {run.title}", "",
             "| | |", "|---|---|",
             f"| suite | `{m['suite']}` |",
             f"| date | {m['date']} |",
             f"| GPU | {_cell(m['gpu'])} |",
             f"| driver | {_cell(m['driver'])} |",
             f"| commit | `{m['commit'][:10]}` |" if m["commit"] != "unknown" else "| commit | unknown |",
             f"| command | `{_cell(m['command'])}` |",
             f"| folder | `bench/results/{run.name}/` |", ""]
    if m.get("note"):
        lines += [_cell(m["note"]), ""]
    lines += ["## Files", "", "| file | what it holds |", "|---|---|"]
    lines += [f"| [{f}]({f'#{_anchor(f)}' if f.endswith('.md') else f'{run.name}/{f}'}) | "
              f"{_cell(m['files'].get(f, ''))} |" for f in run.files] + [""]

    files = run.files
    stems = list(dict.fromkeys(f.rsplit(".", 1)[0] for f in files))
    for stem in stems:
        section = []
        json_name, md_name = f"{stem}.json", f"{stem}.md"
        data = json.loads((run.path / json_name).read_text()) if json_name in files else None
        mode = _bench(data)
        plot_title = f"{run.title}: {stem}"
        if mode:
            section += [_bench_summary(data), ""]
        if mode == "sweep":
            name = f"{run.name}/{stem}-pareto.png"
            assets[name] = sweep_plot(data, plot_title)
            section += [f"![{stem}: time against error, Pareto front]({name})", ""]
        if mode == "table":
            png = passes_plot(data, plot_title)
            if png:
                name = f"{run.name}/{stem}-passes.png"
                assets[name] = png
                section += [f"![{stem}: ms per pass]({name})", ""]
            if data.get("ceiling"):
                section += ["**The ceiling**", "", ceiling_markdown(data["ceiling"]), ""]
                png = ceiling_plot(data, plot_title)
                if png:
                    name = f"{run.name}/{stem}-ceiling.png"
                    assets[name] = png
                    section += [f"![{stem}: share of the ceiling]({name})", ""]
        if md_name in files:
            section += [_demote((run.path / md_name).read_text()), ""]
        elif mode == "table":
            from app.measure.bench.markdown import table_markdown
            section += [_demote(table_markdown(data)), ""]
        elif mode == "sweep":
            from app.measure.bench.markdown import sweep_markdown
            s = _sweep(data)
            section += [sweep_markdown(s["points"], s["error"], s["cost"], s["defaults"]), ""]
        if f"{stem}.txt" in files:
            section += ["```text", (run.path / f"{stem}.txt").read_text().rstrip(), "```", ""]
        if f"{stem}.png" in files:
            section += [f"![{stem}.png, as the run drew it]({run.name}/{stem}.png)", ""]
        if section:
            lines += [f"## {stem} {{ #{_anchor(stem)} }}", ""] + section
    return "\n".join(lines).rstrip() + "\n", assets


def index_page(runs: list[Run]) -> str:
    lines = ["# Results", "",
             "Every run of the benchmarks that is kept: one folder per run under `bench/results/`, named by "
             "date and GPU, with a `manifest.json` (suite, date, commit, GPU, driver, command, files). "
             "These pages are made from those folders when the site is built. "
             "How to make a run of your own: [Benchmarks](../benchmarks.md).", "",
             "| run | date | GPU | driver | suite | commit |", "|---|---|---|---|---|---|"]
    for r in runs:
        m = r.manifest
        lines.append(f"| [{r.name}]({r.name}.md) | {m['date']} | {_cell(m['gpu'])} | {_cell(m['driver'])} | "
                     f"`{m['suite']}` | `{m['commit'][:10]}` |")
    return "\n".join(lines) + "\n"


def headline_markdown(path: Path) -> str:
    """The README's performance table from one table JSON: per scene, classic and accel3 GPU ms and accel3's fps,
    of the default look's rows where the table times several looks."""
    data = json.loads(path.read_text())
    w, h = data["resolution"]
    configurations = data["configurations"]
    if any(c.get("look") == DEFAULT_LOOK for c in configurations):
        configurations = [c for c in configurations if c.get("look") == DEFAULT_LOOK]
    by = {(c["scene"], c["method"]): c for c in configurations}
    scenes = list(dict.fromkeys(c["scene"] for c in configurations))
    shadows = {c.get("shadows") for c in configurations}
    rows = [f"| {w} x {h}{', shadows' if shadows == {True} else ''} | classic | accel3 | accel3 fps (GPU time) |",
            "|---|---|---|---|"]
    for s in scenes:
        classic, accel = _gpu_ms(by[s, "classic"]["total_ms"]), _gpu_ms(by[s, "accel3"]["total_ms"])
        fps = "-" if not accel else f"{1000.0 / accel:.0f}"
        rows.append(f"| {s} | {classic:.2f} ms | {accel:.2f} ms | {fps} |")
    return "\n".join(rows)
