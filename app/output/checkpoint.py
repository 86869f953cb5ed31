"""A long command's checkpoint: a folder beside its output, `.NAME.DIGEST.SUFFIX`, that keeps the pieces it
has finished so that a stopped run resumes with them (a poster's tiles: app/output/poster_checkpoint.py; a
mesh's slabs: app/output/mesh_slabs.py).

DIGEST is a hash of the settings that the output's bytes depend on. The folder holds a manifest (the output's
name, the digest, the settings, how many pieces there are) and a lock (flock, released by the kernel when the
process dies, however it dies) so that two runs never share it. A checkpoint of the same output with other
settings is removed, with one line for the caller to print. Each kind of checkpoint keeps its pieces in its
own files; this module only finds, opens, clears and removes the folder.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from app.errors import UserError
from app.output.atomic import folder_of, write_text
from app.output.images import ImageError

LOCK = "lock"


@dataclass(frozen=True)
class Kind:
    """One kind of checkpoint: its folder's suffix and manifest, and the words its messages use."""
    suffix: str          # ".poster"
    manifest: str        # "poster.json"
    noun: str            # "poster": the manifest's mandelbulb_NOUN_checkpoint, and the messages'
    doing: str           # "rendering this poster": what another run holding the folder is doing
    unit: str            # "tiles": the pieces, and the manifest's key for how many there are
    pieces: str          # "*.npy": the files of finished pieces, counted when a stale folder is removed


def settings_digest(settings: dict) -> str:
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:16]


def open_checkpoint(kind: Kind, out, settings: dict, total: int, layout: int, say) -> tuple[Path, int, bool]:
    """(folder, lock, kept) of the checkpoint of `out` for `settings`: kept is True where an earlier run's
    folder with these settings is there to resume, else it is new or cleared, with its manifest written. A
    left-over checkpoint of `out` with other settings is removed (say() names it). Raises UserError when
    another process holds this one."""
    out = Path(out)
    digest = settings_digest(settings)
    parent = folder_of(out)
    folder = parent / _checkpoint_name(out.name, digest, kind.suffix)
    for other in sorted(parent.glob(f".*{kind.suffix}")):
        if other != folder and other.is_dir() and _output_of(other, kind) == out.name:
            _remove_unused(other, out, kind, say)
    try:
        folder.mkdir()
        fresh = True
    except FileExistsError:
        fresh = False
    except OSError as e:
        raise ImageError(f"cannot write {str(out)!r}: {e.strerror or e}") from None
    lock_fd = lock(folder)
    if lock_fd is None:
        raise UserError(f"another mandelbulb is {kind.doing} to {str(out)!r} (its checkpoint {str(folder)!r} is "
                        f"in use)")
    if fresh or read_manifest(folder, kind).get("settings") != settings:
        clear(folder)
        write_text(folder / kind.manifest, json.dumps({f"mandelbulb_{kind.noun}_checkpoint": layout,
                                                       "output": out.name, "digest": digest, kind.unit: total,
                                                       "settings": settings}, indent=1) + "\n")
        return folder, lock_fd, False
    return folder, lock_fd, True


def clear(folder: Path) -> None:
    """Everything in the folder but its lock."""
    for path in folder.iterdir():
        if path.name != LOCK:
            remove_path(path)


def _checkpoint_name(output_name: str, digest: str, suffix: str) -> str:
    """`.NAME.DIGEST.SUFFIX`, NAME shortened to what the file system allows in one name."""
    name = output_name
    while len(os.fsencode(f".{name}.{digest}{suffix}")) > 255:
        name = name[:-1]
    return f".{name}.{digest}{suffix}"


def read_manifest(folder: Path, kind: Kind) -> dict:
    try:
        data = json.loads((folder / kind.manifest).read_text())
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        return {}


def _output_of(folder: Path, kind: Kind) -> str | None:
    """The output a checkpoint folder belongs to: its manifest's, else the one its name begins with
    (a run killed before it wrote the manifest)."""
    output = read_manifest(folder, kind).get("output")
    if isinstance(output, str):
        return output
    name = folder.name[1:-len(kind.suffix)]
    return name.rpartition(".")[0] or None


def _remove_unused(folder: Path, out: Path, kind: Kind, say) -> None:
    """A checkpoint of `out` with other settings: removed unless a running process holds it."""
    lock_fd = lock(folder)
    if lock_fd is None:
        return              # another run is writing another output to the same file: its business
    manifest = read_manifest(folder, kind)
    pieces = sum(1 for p in folder.glob(kind.pieces))
    try:
        shutil.rmtree(folder)
    except OSError as e:
        raise ImageError(f"cannot remove the old checkpoint {str(folder)!r}: {e.strerror or e}") from None
    finally:
        os.close(lock_fd)
    say(f"removed {folder.name}, the checkpoint of an earlier {kind.noun} to {out.name} with other settings "
        f"({pieces} of {manifest.get(kind.unit, '?')} {kind.unit})")


def lock(folder: Path) -> int | None:
    """An exclusive lock on the folder (the kernel drops it when the process ends, however it ends);
    None where another process holds it."""
    try:
        fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as e:
        raise ImageError(f"cannot write the checkpoint {str(folder)!r}: {e.strerror or e}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return fd


def remove_path(path: Path) -> None:
    """Remove a file or a folder with what it holds; nothing where there is none."""
    with contextlib.suppress(FileNotFoundError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()


class Store:
    """What every checkpoint folder does with its arrays and its lock: a subclass keeps `folder` and
    `_lock` (open_checkpoint's folder and lock)."""
    folder: Path
    _lock: int | None

    def save_array(self, path: Path, a) -> None:
        """`a` as .npy at `path`: written under a temporary name and renamed, so complete or absent."""
        import numpy as np

        tmp = path.with_name(path.name + ".tmp")
        try:
            with open(tmp, "wb") as f:
                np.save(f, np.ascontiguousarray(a), allow_pickle=False)
            os.replace(tmp, path)
        except OSError as e:
            remove_path(tmp)
            raise ImageError(f"cannot write the checkpoint {str(path)!r}: {e.strerror or e}") from None

    def release(self) -> None:
        """Unlock, keeping the folder for the next run."""
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def remove(self) -> None:
        self.release()
        shutil.rmtree(self.folder, ignore_errors=True)
