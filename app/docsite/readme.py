"""The README's generated tables, between `<!-- NAME:begin -->` and `<!-- NAME:end -->` markers:
`python -m app.docsite.readme` rewrites them in place from the code (the commands from argparse, the
parameters from their declaration, the controls from BINDINGS, the performance table from the results
file its marker names); tests/test_docs.py checks that the README is what this makes of it."""

from __future__ import annotations

import re
import sys
from pathlib import Path

from app.docsite import reference, results

README = reference.ROOT / "README.md"

#: marker name -> the table it holds (the performance marker also names its results file)
SECTIONS = {
    "commands": lambda arg: reference.commands_markdown(),
    "parameters": lambda arg: reference.parameters_markdown(),
    "controls": lambda arg: reference.controls_markdown(),
    "performance": lambda arg: results.headline_markdown(reference.ROOT / arg),
}

_SECTION = re.compile(r"(<!-- ([a-z]+):begin(?: (\S+))? -->\n)(.*?)(\n<!-- \2:end -->)", re.S)


def regenerate(text: str) -> str:
    """The text with every marked section replaced by what its generator makes now."""
    def section(m):
        make = SECTIONS.get(m.group(2))
        if make is None:
            raise ValueError(f"README.md: unknown generated section {m.group(2)!r} (known: {', '.join(SECTIONS)})")
        return m.group(1) + make(m.group(3)) + m.group(5)
    return _SECTION.sub(section, text)


def sections(text: str) -> list[str]:
    """The names of the marked sections, in order."""
    return [m.group(2) for m in _SECTION.finditer(text)]


def main(argv=None) -> int:
    """Rewrite README.md's generated sections (or those of the file given)."""
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else README
    text = path.read_text()
    new = regenerate(text)
    if new != text:
        path.write_text(new)
    print(f"{path}: {', '.join(sections(new))} {'rewritten' if new != text else 'already current'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
