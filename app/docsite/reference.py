"""Reference pages from the code's own tables: every command and flag (the CLI's argparse parser), the
parameter table, the built-in scenes, the viewer's controls, the benchmark suites and targets, the
package layout (module docstrings) and the dependencies' licences."""

from __future__ import annotations

import argparse
import ast
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _cell(text) -> str:
    """Text as one markdown table cell: one line, pipes escaped."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _subparsers_action(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """Subcommand name -> its parser, in the order `mandelbulb --help` lists them."""
    return dict(_subparsers_action(parser).choices)


def _parser(parser):
    if parser is None:
        from app.cli.commands import build_parser
        parser = build_parser()          # every subcommand built in full
    return parser


def commands_markdown(parser: argparse.ArgumentParser | None = None) -> str:
    """The commands table (README and the user guide): each subcommand and its one-line help."""
    rows = ["| command | what it does |", "|---|---|"]
    for choice in _subparsers_action(_parser(parser))._choices_actions:
        rows.append(f"| `mandelbulb {choice.dest}` | {_cell(choice.help)} |")
    return "\n".join(rows)


def _value(action: argparse.Action) -> str:
    if action.nargs == 0:
        return ""
    if action.choices is not None:
        return " \\| ".join(f"`{c}`" for c in action.choices)
    name = action.metavar or (action.dest.upper() if action.option_strings else action.dest)
    return f"`[{name}]`" if action.nargs == "?" else f"`{name}`"


def _default(action: argparse.Action) -> str:
    d = action.default
    if d is None or d is argparse.SUPPRESS or (action.nargs == 0 and d is False):
        return ""
    if isinstance(action, argparse.BooleanOptionalAction):
        return "on" if d else "off"
    return f"`{d}`"


def _flag_rows(actions, formatter) -> list[str]:
    rows = ["| flag | value | default | meaning |", "|---|---|---|---|"]
    for a in actions:
        names = ", ".join(f"`{s}`" for s in a.option_strings) or f"`{a.metavar or a.dest}`"
        meaning = formatter._expand_help(a) if a.help else ""
        rows.append(f"| {names} | {_value(a)} | {_default(a)} | {_cell(meaning)} |")
    return rows


def cli_reference_markdown(parser: argparse.ArgumentParser | None = None) -> str:
    """Every subcommand with every flag: value, default and help, as argparse holds them."""
    parser = _parser(parser)
    helps = {c.dest: c.help for c in _subparsers_action(parser)._choices_actions}
    lines = []
    for name, sub in subcommands(parser).items():
        lines += [f"## `mandelbulb {name}`", "", _cell(sub.description or helps.get(name) or ""), ""]
        formatter = sub._get_formatter()
        for group in sub._action_groups:
            actions = [a for a in group._group_actions
                       if a.help is not argparse.SUPPRESS and not isinstance(a, argparse._HelpAction)]
            if not actions:
                continue
            if group.title not in ("positional arguments", "options", "optional arguments"):
                lines += [f"**{group.title}**", ""]
            lines += _flag_rows(actions, formatter) + [""]
    return "\n".join(lines).rstrip() + "\n"


def parameters_markdown() -> str:
    from app.model.params import parameter_table_markdown
    return parameter_table_markdown()


def scenes_markdown() -> str:
    """The built-in scenes (app/model/scenes/*.json) and what each shows (its `description`)."""
    from app.model.params import SCENE_DIR, builtin_scenes
    rows = ["| scene | what it shows |", "|---|---|"]
    for name in builtin_scenes():
        text = json.loads((SCENE_DIR / f"{name}.json").read_text()).get("description", "")
        rows.append(f"| `{name}` | {_cell(text)} |")
    return "\n".join(rows)


def controls_markdown() -> str:
    from app.view.bindings import bindings_markdown
    return bindings_markdown()


# -- the benchmark suites and targets ---------------------------------------------------------------



def suites_markdown() -> str:
    """A section per suite of app/measure/bench/suites.py: what it measures, the command that runs it,
    its measurements with their time caps, and the bench flags of those that are bench tables (at the
    first suite that has each)."""
    import shlex
    from app.measure.bench.suites import SUITES
    lines, shown = [], set()
    for suite in SUITES.values():
        lines += [f"### `{suite.name}`", "", f"Measures {_cell(suite.what)}.", "",
                  f"    mandelbulb bench --suite {suite.name}", ""]
        if suite.budget_s is not None:
            lines += [f"At most {suite.budget_s:.0f} s in all, in this order: a measurement whose cap would pass "
                      "that gets what is left, and one with nothing left is not run.", ""]
        lines += ["| measurement | what it measures | time cap |", "|---|---|---|"]
        for m in suite.measurements:
            same = "" if m.needs_gpu else " (a count or an image's error: the same on any GPU, llvmpipe measures it)"
            lines.append(f"| `{m.name}` | {_cell(m.what)}{same} | {m.cap_s:.0f} s |")
        tables = [m for m in suite.measurements if m.kind in ("table", "sweep") and m.name not in shown]
        shown.update(m.name for m in tables)
        if tables:
            lines += ["", "As `mandelbulb bench` runs (each with `--out` in the results folder):", ""]
            lines += [f"- `{m.name}`: `mandelbulb bench {shlex.join(m.bench_argv())}`" for m in tables]
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def targets_markdown() -> str:
    """The targets of app/measure/bench/targets.py: what each asks, its bound, the suite and measurement
    that measure it, and where it was set."""
    from app.measure.bench.targets import TARGETS, bound_text
    rows = ["| target | bound | suite: measurement | set by |", "|---|---|---|---|"]
    for t in TARGETS:
        rows.append(f"| {_cell(t.text)} | {_cell(bound_text(t))} | `{t.suite}`: `{t.measurement}` | {t.source} |")
    return "\n".join(rows)


# -- the package layout ---------------------------------------------------------------------------

_SENTENCE_END = re.compile(r"(?<=[^.\s]{2})\.(?=\s+[A-Z`(]|\s*$)")


def first_sentence(text: str) -> str:
    """The first sentence of a docstring's or comment's first paragraph, on one line."""
    para = " ".join(text.strip().split("\n\n")[0].split())
    m = _SENTENCE_END.search(para)
    return para[:m.end()] if m else para


def module_summary(path: Path) -> str:
    """A Python module's docstring, first sentence ("" without one)."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))
    return first_sentence(doc) if doc else ""


def shader_summary(path: Path) -> str:
    """A shader's leading comment block (the first `//` lines within its first few lines), first sentence."""
    lines, started = [], False
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines()):
        s = line.strip()
        if s.startswith("//"):
            started = True
            lines.append(s[2:].strip())
        elif started or i >= 4:
            break
    return first_sentence(" ".join(lines)) if lines else ""


def layout_markdown(root: Path = ROOT) -> str:
    """One table per package of app/ and per shader folder: each file and the first sentence of what it
    says it does. Read from the tree at build time, so it follows every move."""
    lines = []
    packages = sorted({p.parent for p in (root / "app").rglob("*.py")}, key=lambda d: d.relative_to(root).parts)
    for pkg in packages:
        rel = pkg.relative_to(root).as_posix()
        init = pkg / "__init__.py"
        lines += [f"### `{rel}/`", ""]
        if init.is_file() and module_summary(init):
            lines += [module_summary(init), ""]
        lines += ["| file | what it does |", "|---|---|"]
        for f in sorted(pkg.glob("*.py")):
            if f.name == "__init__.py":
                continue
            summary = module_summary(f) or (f"`python -m {rel.replace('/', '.')}`" if f.name == "__main__.py" else "")
            lines.append(f"| `{f.name}` | {_cell(summary)} |")
        lines.append("")
    for folder in (root / "shaders", root / "shaders" / "fractals"):
        files = sorted(p for p in folder.iterdir() if p.suffix in (".glsl", ".comp", ".frag", ".vert"))
        if not files:
            continue
        lines += [f"### `{folder.relative_to(root).as_posix()}/`", "", "| file | what it does |", "|---|---|"]
        lines += [f"| `{f.name}` | {_cell(shader_summary(f))} |" for f in files] + [""]
    return "\n".join(lines).rstrip() + "\n"


# -- licences -----------------------------------------------------------------------------------------

#: every dependency of pyproject.toml (all extras) -> (its licence, what its package metadata says:
#: any one of these strings in License-Expression, License or a licence classifier). tests/test_docs.py
#: checks both against the installed packages, so a dependency that changes its licence fails CI.
DEPENDENCY_LICENCES: dict[str, tuple[str, tuple[str, ...]]] = {
    "moderngl": ("MIT", ("MIT",)),
    "glfw": ("MIT (pyGLFW; the GLFW library it bundles: zlib)", ("MIT",)),
    "numpy": ("BSD-3-Clause", ("BSD-3-Clause",)),
    "openimageio": ("Apache-2.0", ("Apache-2.0", "Apache Software License")),
    "isal": ("PSF-2.0 (python-isal; the ISA-L library it bundles: BSD-3-Clause)", ("PSF-2.0",)),
    "tqdm": ("MPL-2.0 AND MIT", ("MPL-2.0",)),
    "imgui-bundle": ("MIT", ("MIT",)),
    "av": ("BSD-3-Clause (PyAV); its wheels bundle FFmpeg (LGPL-3.0-or-later) linked with libx264 and libx265 "
           "(GPL-2.0-or-later)", ("BSD-3-Clause",)),
    "ray": ("Apache-2.0", ("Apache 2.0", "Apache-2.0", "Apache Software License")),
    "matplotlib": ("PSF-based matplotlib licence", ("Python Software Foundation License", "matplotlib")),
    "flip-evaluator": ("BSD-3-Clause", ("BSD",)),
    "scikit-image": ("BSD-3-Clause (a few files BSD-2-Clause or MIT)", ("BSD-3-Clause",)),
    "trimesh": ("MIT", ("MIT",)),
    "fast-simplification": ("MIT", ("MIT",)),
    "pillow": ("MIT-CMU (the HPND licence)", ("MIT-CMU", "HPND")),
    "pytest": ("MIT", ("MIT",)),
    "pytest-xvfb": ("MIT", ("MIT",)),
    "hypothesis": ("MPL-2.0", ("MPL-2.0",)),
    "mkdocs": ("BSD-2-Clause", ("BSD-2-Clause", "BSD License")),
    "mkdocs-material": ("MIT", ("MIT",)),
}


def _normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def pyproject_dependencies(root: Path = ROOT) -> dict[str, list[str]]:
    """Normalised dependency name -> the groups that need it ("install" and the extras); an extra that
    names the project's own other extras (test: mandelbulb[docs,bench]) needs what those need."""
    import tomllib
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    groups = {"install": project.get("dependencies", []), **project.get("optional-dependencies", {})}
    out: dict[str, list[str]] = {}
    for group, reqs in groups.items():
        for req in reqs:
            name = _normal(re.match(r"[A-Za-z0-9_.-]+", req).group(0))
            if name == _normal(project["name"]):
                continue                 # the project's own extras: their packages are listed under them
            out.setdefault(name, []).append(group)
    return out


def licences_markdown(root: Path = ROOT) -> str:
    rows = ["| package | needed by | licence |", "|---|---|---|"]
    for name, groups in pyproject_dependencies(root).items():
        licence = DEPENDENCY_LICENCES.get(name, ("(not checked)",))[0]
        rows.append(f"| `{name}` | {', '.join(groups)} | {_cell(licence)} |")
    return "\n".join(rows)


def licence_text(root: Path = ROOT) -> str:
    return "```text\n" + (root / "LICENSE").read_text().rstrip() + "\n```"


#: the markers a docs page may hold (`<!-- generated: NAME -->`) and what replaces each
GENERATED = {
    "commands": commands_markdown,
    "cli-reference": cli_reference_markdown,
    "parameters": parameters_markdown,
    "scenes": scenes_markdown,
    "viewer-controls": controls_markdown,
    "package-layout": layout_markdown,
    "licences": licences_markdown,
    "licence-text": licence_text,
    "suites": suites_markdown,
    "targets": targets_markdown,
}
