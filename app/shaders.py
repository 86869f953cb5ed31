"""GLSL sources from shaders/: includes, #defines, compile errors as `shaders/FILE:LINE: message`.

`#include "name.glsl"` is resolved relative to the shader directory, nests, and a cycle is an
error. Every included chunk is preceded by `#line N ID` with an integer file id (Mesa rejects
file names in #line), so the driver's error locations map back to the file that holds the line.
Defines are inserted after `#version` and are part of a program's cache key (`ProgramSource.key`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

SHADER_DIR = Path(__file__).resolve().parent.parent / "shaders"

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
# an include inside a skipped #if block takes its #line resync with it: resync after these too
_CONDITIONAL_END = re.compile(r"^\s*#\s*(endif|else|elif)\b")
# Mesa: "0:12(5): error: ...", NVIDIA: "0(12) : error C0000: ..."
_ERROR_LOCATIONS = (re.compile(r"^\s*(?:ERROR:\s*)?(\d+):(\d+)\(\d+\):\s*(.*)$"),
                    re.compile(r"^\s*(?:ERROR:\s*)?(\d+)\((\d+)\)\s*:\s*(.*)$"),
                    re.compile(r"^\s*(?:ERROR:\s*)?(\d+):(\d+):\s*(.*)$"))


class ShaderError(RuntimeError):
    """A shader failed to load or compile; str() is one `shaders/FILE:LINE: message` line per error."""


@dataclass
class ProgramSource:
    """One stage's source with its included files, as sent to the driver."""
    text: str
    files: list[Path] = field(default_factory=list)   # index = #line file id

    def mtimes(self) -> dict[Path, float]:
        out = {}
        for f in self.files:
            try:
                out[f] = f.stat().st_mtime_ns
            except OSError:
                out[f] = -1
        return out

    def map_error(self, driver_message: str, shader_dir: Path) -> str:
        """Driver log -> lines of `shaders/FILE:LINE: message` (unmapped lines are kept as they are)."""
        lines = []
        for raw in driver_message.strip().splitlines():
            for pattern in _ERROR_LOCATIONS:
                m = pattern.match(raw)
                if m and int(m.group(1)) < len(self.files):
                    lines.append(f"{_display(self.files[int(m.group(1))], shader_dir)}:{m.group(2)}: "
                                 f"{m.group(3).strip()}")
                    break
            else:
                text = raw.strip()
                if text and not text.startswith("GLSL Compiler failed") and not set(text) <= {"="} \
                        and text not in ("vertex_shader", "fragment_shader", "compute_shader"):
                    lines.append(text)
        return "\n".join(lines)


def _display(path: Path, shader_dir: Path) -> str:
    try:
        return f"shaders/{path.relative_to(shader_dir).as_posix()}"
    except ValueError:
        return str(path)


def load(name: str, defines: dict[str, object] | None = None, shader_dir: Path = SHADER_DIR) -> ProgramSource:
    """Read shaders/NAME, resolve includes, insert defines after #version."""
    shader_dir = Path(shader_dir)
    src = ProgramSource(text="")
    body = _expand(shader_dir / name, shader_dir, src, stack=())
    lines = body.split("\n")
    if not lines or not lines[0].startswith("#version"):
        raise ShaderError(f"{_display(shader_dir / name, shader_dir)}:1: the first line must be #version")
    define_lines = [f"#define {k} {'' if v is True else v}".rstrip()
                    for k, v in sorted((defines or {}).items()) if v is not False and v is not None]
    src.text = "\n".join([lines[0], *define_lines, "#line 2 0", *lines[1:]])
    return src


def _expand(path: Path, shader_dir: Path, src: ProgramSource, stack: tuple[Path, ...]) -> str:
    path = path.resolve()
    if path in stack:
        chain = " -> ".join(_display(p, shader_dir) for p in (*stack, path))
        raise ShaderError(f"{_display(stack[-1], shader_dir)}: include cycle: {chain}")
    try:
        text = path.read_text()
    except OSError:
        where = _display(stack[-1], shader_dir) if stack else "shaders"
        raise ShaderError(f"{where}: cannot read included file {_display(path, shader_dir)}")
    if path not in src.files:
        src.files.append(path)
    file_id = src.files.index(path)
    out = []
    for number, line in enumerate(text.split("\n"), start=1):
        m = _INCLUDE.match(line)
        if m:
            out.append(_expand(shader_dir / m.group(1), shader_dir, src, (*stack, path)))
            out.append(f"#line {number + 1} {file_id}")
        elif _CONDITIONAL_END.match(line):
            out += [line, f"#line {number + 1} {file_id}"]
        else:
            out.append(line)
    if stack:  # an included file: its first line is line 1 of its own id
        out.insert(0, f"#line 1 {file_id}")
    return "\n".join(out)
