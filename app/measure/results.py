"""Result files of bench and stress: JSON (non-finite numbers as strings), written atomically, never
over an existing file unless asked; the GPU they ran on."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from app.errors import UserError
from app.output.atomic import atomic_path


def json_safe(x):
    if isinstance(x, float):
        return x if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return json_safe(x.item())
    return x


def write_json(data: dict, path: Path) -> None:
    """`data` as JSON into `path`, atomically (check_target has said before measuring that it can be)."""
    try:
        with atomic_path(path) as tmp, open(tmp, "w") as f:
            json.dump(json_safe(data), f, indent=1, allow_nan=False)
            f.write("\n")
    except OSError as e:
        raise UserError(f"cannot write {str(path)!r}: {e.strerror or e}") from None


def check_target(path: Path, replace: bool) -> None:
    """Before any measuring: an existing file is kept unless --replace, and the file can be written."""
    from app.output.images import ImageError, check_writable

    try:
        exists = path.exists()
    except (OSError, ValueError):
        exists = False           # check_writable says what is wrong with the path
    if exists and not replace:
        raise UserError(f"{str(path)!r} exists; pass --replace to overwrite it, or choose another --out")
    try:
        check_writable(path)
    except ImageError as e:
        raise UserError(str(e)) from None


def gpu_info(ctx) -> dict:
    info = ctx.info
    return {"renderer": info.get("GL_RENDERER"), "vendor": info.get("GL_VENDOR"),
            "version": info.get("GL_VERSION")}
