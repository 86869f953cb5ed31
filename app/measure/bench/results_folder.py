"""A suite's results folder: its name (date and GPU, never an existing one), its manifest, the commit
measured, and the archive that carries it back from a lent machine.

    bench/results/<YYYY-MM-DD>-<gpu>[-<n>]/
        manifest.json   {"suite", "date", "commit", "gpu" (GL_RENDERER), "driver" (GL_VERSION),
                         "command", "files": {name: what it holds}, ...}
        NAME.json       one per measurement (a bench table's or sweep's JSON, or a probe's)
        NAME.md         its tables
"""

from __future__ import annotations

import os
import re
import subprocess
import tarfile
from pathlib import Path

from app.measure.bench.outputs import SOURCE_ROOT
from app.measure.results import write_json
from app.errors import UserError
from app.output.atomic import atomic_path

MANIFEST = "manifest.json"
RESULTS_ROOT = Path("bench") / "results"

#: words of a GL_RENDERER string that do not tell one card from another
_NOISE = re.compile(r"^(nvidia|amd|ati|intel|\(r\)|\(tm\)|geforce|radeon|corporation|graphics|\d+gb|hbm\d*e?|"
                    r"gddr\d*x?|pcie|sxm\d*|nvl|mesa)$")


def gpu_slug(renderer: str | None) -> str:
    """A short lower-case name of the card for a folder: "NVIDIA H100 80GB HBM3/PCIe/SSE2" -> "h100",
    "NVIDIA GeForce RTX 4090/PCIe/SSE2" -> "rtx-4090", "llvmpipe (LLVM 19.1.7, 256 bits)" ->
    "llvmpipe"; "gpu" where nothing is left."""
    text = (renderer or "").split("/")[0]
    text = re.sub(r"\(.*?\)", " ", text)          # the driver's details in brackets
    words = [w for w in re.split(r"[^a-z0-9]+", text.lower()) if w and not _NOISE.match(w)]
    return "-".join(words[:3]) or "gpu"


def new_folder(root: Path, date: str, slug: str) -> Path:
    """root/DATE-SLUG, or with -2, -3 ... the first name not taken."""
    base = root / f"{date}-{slug}"
    folder, n = base, 1
    while folder.exists():
        n += 1
        folder = base.with_name(f"{base.name}-{n}")
    return folder


def make_folder(folder: Path) -> None:
    """Create the results folder (and its parents); it must not exist: a run never adds to another's."""
    if folder.exists():
        raise UserError(f"{str(folder)!r} exists; a suite writes a new folder: choose another --out")
    try:
        folder.mkdir(parents=True)
    except OSError as e:
        raise UserError(f"cannot create the results folder {str(folder)!r}: {e.strerror or e}") from None


def commit_of(explicit: str | None = None) -> tuple[str, bool | None]:
    """(the commit measured, whether the checkout had uncommitted changes): --commit, else
    $MANDELBULB_COMMIT, else `git rev-parse HEAD` of the package's checkout, else "unknown" (a
    device's copy of the tree has no git); dirty is None where git did not say."""
    given = explicit or os.environ.get("MANDELBULB_COMMIT")
    if given:
        return given, None
    def git(*args):
        return subprocess.run(["git", *args], cwd=SOURCE_ROOT, capture_output=True, text=True, timeout=10)
    try:
        head = git("rev-parse", "HEAD")
        if head.returncode != 0:
            return "unknown", None
        status = git("status", "--porcelain", "--untracked-files=no")
        return head.stdout.strip(), bool(status.stdout.strip()) if status.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return "unknown", None


def check_pack(path: Path) -> None:
    """Before measuring: the archive is a new .tgz / .tar.gz file in a folder that exists."""
    if not path.name.endswith((".tgz", ".tar.gz")):
        raise UserError(f"--pack must name a .tgz or .tar.gz file, got {str(path)!r}")
    if path.exists():
        raise UserError(f"{str(path)!r} exists; --pack writes a new archive: choose another name")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise UserError(f"cannot write {str(path)!r}: the folder {str(parent)!r} does not exist")


def pack(folder: Path, path: Path) -> None:
    """The folder into a gzipped tar (its members under the folder's name), replaced atomically, so
    that an archive taken back at any moment holds every measurement finished by then."""
    try:
        with atomic_path(path) as tmp, tarfile.open(tmp, "w:gz") as tar:
            tar.add(folder, arcname=folder.name)
    except OSError as e:
        raise UserError(f"cannot write the archive {str(path)!r}: {e.strerror or e}") from None


def save(folder: Path, manifest: dict, pack_path: Path | None = None) -> None:
    """The manifest into the folder, then the folder into the archive (if any)."""
    write_json(manifest, folder / MANIFEST)
    if pack_path is not None:
        pack(folder, pack_path)
