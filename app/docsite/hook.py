"""mkdocs hooks (mkdocs.yml `hooks:`): the generated parts of the site, made at build time so that
nothing generated is committed.

- on_config: the Results section of the nav gets one entry per run folder of bench/results/.
- on_files: the results pages and their plots, the raw files of every run, the changelog
  (CHANGELOG.md), and the pictures the pages show (captures/) join the site's files.
- on_page_markdown: each `<!-- generated: NAME -->` marker of a page is replaced by the table
  app/docsite/reference.py's GENERATED[NAME] makes; an unknown name fails the build."""

from __future__ import annotations

import re
import sys
from pathlib import Path

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

# the site documents the tree this hook is in: its `app` comes first, whatever else is installed
_TREE = str(Path(__file__).resolve().parents[2])
if _TREE not in sys.path:
    sys.path.insert(0, _TREE)

from app.docsite import reference, results  # noqa: E402

ROOT = reference.ROOT

#: pictures outside docs/ that pages show, as paths from the repository root (the same path in the site)
PICTURES = ("captures/samples/*.png", "captures/panel.png")

MARKER = re.compile(r"<!-- generated: ([a-z-]+) -->")


def _runs() -> list[results.Run]:
    try:
        return results.load_runs()
    except results.ResultsError as e:
        raise PluginError(str(e)) from None


def on_config(config):
    runs = _runs()
    section = ["results/index.md", *({r.name: f"results/{r.name}.md"} for r in runs)]
    for i, entry in enumerate(config["nav"] or []):
        if isinstance(entry, dict) and "Results" in entry:
            config["nav"][i] = {"Results": section}
            break
    else:
        raise PluginError("mkdocs.yml's nav has no Results entry for the results pages")
    return config


def on_files(files, config):
    runs = _runs()
    files.append(File.generated(config, "results/index.md", content=results.index_page(runs)))
    for run in runs:
        page, assets = results.run_page(run)
        files.append(File.generated(config, f"results/{run.name}.md", content=page))
        for name, png in assets.items():
            files.append(File.generated(config, f"results/{name}", content=png))
        for name in results.raw_files(run):
            files.append(File.generated(config, f"results/{run.name}/{name}", abs_src_path=str(run.path / name)))
    changelog = (ROOT / "CHANGELOG.md").read_text().replace("](docs/", "](")
    files.append(File.generated(config, "changelog.md", content=changelog))
    for pattern in PICTURES:
        for path in sorted(ROOT.glob(pattern)):
            files.append(File.generated(config, path.relative_to(ROOT).as_posix(), abs_src_path=str(path)))
    return files


def on_page_markdown(markdown, page, config, files):
    def generated(m):
        make = reference.GENERATED.get(m.group(1))
        if make is None:
            raise PluginError(f"{page.file.src_uri}: unknown generated table {m.group(1)!r} "
                              f"(known: {', '.join(reference.GENERATED)})")
        return make()
    return MARKER.sub(generated, markdown)
