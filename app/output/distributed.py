"""`--ray [ADDRESS]`: animation frames and poster tiles as Ray tasks, one GPU each.

Imported only when --ray is given (render and view never import Ray; Ray is the optional extra
`ray`). Without an address a local cluster is started (and shut down at the end); with one
(`auto`, `HOST:6379`, `ray://HOST:10001`) the driver joins that cluster, whose nodes need mandelbulb
installed.

Each task asks for `gpus_per_task` GPUs (default 1) on a cluster that has GPUs, else one CPU (a
CPU-only cluster renders on Mesa's llvmpipe). A task renders on the EGL device whose index is the GPU
id Ray assigned it (`ray.get_gpu_ids()`; on a CPU-only cluster the --gpu device) with one EGL context
and renderer per worker process, kept for the worker's next tasks, so shaders compile once per
worker. A frame task writes its frame file itself, atomically (app/output/frame_writer.py), and skips a
frame that is already on disk: a task retried after its worker died (`max_retries`) therefore never
writes a frame twice and none is lost. A video's frame task returns its 8-bit RGB, which the driver
hands to the video's encoders (app/output/video.py); a tile task returns its pixels, which the driver
streams into the poster (app/output/poster.py); both with a bounded number of tasks in flight. The driver shows one progress bar.
The same renderer and the same conversions run as in a single process, so the files are identical.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from pathlib import Path

from app.errors import UserError

#: a task whose worker process died is run again this many times (Ray's max_retries)
MAX_RETRIES = 3
#: poster tiles in flight per task slot of the cluster: enough to keep every worker busy while the
#: driver writes, few enough that the driver holds only a few tiles' pixels
TILES_IN_FLIGHT_PER_SLOT = 2

_worker: dict = {}   # in a worker process: {"device": int, "ctx": Context, "renderer": Renderer}


def require_ray():
    """The ray module, or the one-line error that says how to install it."""
    try:
        import ray
    except ImportError:
        raise UserError("--ray needs Ray: pip install -e '.[ray]' (or pip install 'ray>=2.9')") from None
    return ray


def connect(address: str | None):
    """Ray, initialised: the cluster this process is already connected to, else the one at `address`,
    else a new local one. Returns (ray, whether this call started the connection)."""
    ray = require_ray()
    if ray.is_initialized():
        return ray, False
    try:
        start(address)
    except (ConnectionError, ValueError, RuntimeError) as e:
        text = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        where = f"at {address!r}" if address else "on this machine"
        raise UserError(f"cannot start or reach a Ray cluster {where}: {text}") from None
    return ray, True


@contextlib.contextmanager
def cluster(address: str | None):
    """`with cluster(address):` connected for the block (started or joined here, left at its end),
    with one line on stderr: the cluster's resources and the seconds it took to start or join."""
    started_at = time.perf_counter()
    ray, started = connect(address)
    res = ray.cluster_resources()
    print(f"Ray cluster {'started' if started else 'joined'} in {time.perf_counter() - started_at:.1f} s: "
          f"{res.get('CPU', 0):g} CPUs, {res.get('GPU', 0):g} GPUs", file=sys.stderr, flush=True)
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()


def start(address: str | None = None, num_cpus: int | None = None):
    """ray.init: join the cluster at `address`, or start a local one (of num_cpus CPUs, default all)."""
    ray = require_ray()
    if not address:
        # the workers of a local cluster are this machine's processes: let them import this very app
        root = str(Path(__file__).resolve().parents[2])
        os.environ["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])
    ray.init(address=address or None, num_cpus=num_cpus, include_dashboard=False, logging_level="warning")
    return ray


def task_options(ray, gpus_per_task: float) -> dict:
    """One GPU per task (or a fraction) where the cluster has GPUs, else one CPU."""
    if not gpus_per_task > 0:
        raise UserError(f"--gpus-per-task must be positive, got {gpus_per_task:g}")
    if ray.cluster_resources().get("GPU", 0) > 0:
        return {"num_gpus": gpus_per_task, "num_cpus": 0, "max_retries": MAX_RETRIES}
    return {"num_cpus": 1, "max_retries": MAX_RETRIES}


def slots(ray, options: dict) -> int:
    """How many tasks the cluster runs at once with these options."""
    res = ray.cluster_resources()
    if "num_gpus" in options:
        return max(1, int(res.get("GPU", 0) / options["num_gpus"]))
    return max(1, int(res.get("CPU", 1)))


# -- in the worker ----------------------------------------------------------------------------------
def worker_renderer(fallback_device: int, width: int, height: int, passes: str = "auto"):
    """This worker's renderer, sized width x height, on the device Ray assigned (made once per worker)."""
    import ray

    from app.gpu.context import headless_context
    from app.gpu.pass_choice import resolve
    from app.gpu.renderer import Renderer

    ids = ray.get_gpu_ids()
    device = int(ids[0]) if ids else fallback_device
    if (_worker.get("device"), _worker.get("passes")) != (device, passes):
        if _worker:
            _worker["renderer"].release()
            _worker["ctx"].release()
        ctx = headless_context(device)
        _worker.update(device=device, passes=passes, ctx=ctx,
                       renderer=Renderer(ctx, width, height, passes=resolve(ctx, passes)))
    renderer = _worker["renderer"]
    renderer.resize(width, height)
    return renderer


def describe_worker() -> str:
    from app.gpu.context import describe
    return describe(_worker["ctx"])


def frame_task(index: int, scene, out: str, fallback_device: int, passes: str = "auto"):
    """Render frame `index` into `out` unless it is there; (index, pid, rendered, device)."""
    from app.output.tasks import render_frame

    renderer = worker_renderer(fallback_device, scene.width, scene.height, passes)
    rendered = render_frame(renderer, scene, Path(out))
    return index, os.getpid(), rendered, describe_worker()


def frame_pixels_task(index: int, scene, fallback_device: int, passes: str = "auto"):
    """Render frame `index` and return its 8-bit RGB (a video's frame); (index, pixels, pid, device)."""
    from app.output.tasks import frame_rgb8

    renderer = worker_renderer(fallback_device, scene.width, scene.height, passes)
    return index, frame_rgb8(renderer, scene), os.getpid(), describe_worker()


def tile_task(scene, rect, fmt: str, fallback_device: int, passes: str = "auto"):
    """The pixels of one poster tile, as the file stores them; (rect, pixels, pid, device)."""
    from app.output.tasks import tile_pixels

    x0, y0, x1, y1 = rect
    renderer = worker_renderer(fallback_device, x1 - x0, y1 - y0, passes)
    return rect, tile_pixels(renderer, scene, rect, fmt), os.getpid(), describe_worker()


# -- in the driver ----------------------------------------------------------------------------------
def _result(ray, ref):
    """The finished task's result; a task that failed for good is one line of error."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayError as e:
        text = str(e).strip().splitlines()
        raise UserError(f"a Ray task failed: {text[-1] if text else type(e).__name__}") from None


def _collect(ray, refs, started: bool, on_result):
    """Wait for every task, in completion order; a task that failed for good ends the run."""
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            on_result(_result(ray, done[0]))
    finally:
        for ref in pending:   # interrupted or failed: stop the rest
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()


def render_frames(jobs, address: str | None, *, gpu: int = 0, gpus_per_task: float = 1.0, passes: str = "auto",
                  progress=None) -> int:
    """Render jobs [(index, scene, path)] as Ray tasks; progress(result) per finished frame, result =
    (index, pid, rendered, device). Returns how many frames were rendered (not found on disk)."""
    ray, started = connect(address)
    try:
        options = task_options(ray, gpus_per_task)
        remote = ray.remote(frame_task).options(**options)
        refs = [remote.remote(index, scene, str(out), gpu, passes) for index, scene, out in jobs]
    except BaseException:
        if started:
            ray.shutdown()
        raise
    rendered = []

    def on_result(result):
        rendered.append(result[2])
        if progress is not None:
            progress(result)

    _collect(ray, refs, started, on_result)
    return sum(rendered)


def _stream(ray, remote, argument_lists: list[tuple], window: int, on_result) -> None:
    """Run remote(*arguments) for each tuple of arguments, at most `window` in flight, on_result(result)
    as each finishes (in completion order); a task that failed for good ends the run, an interrupt
    cancels the tasks in flight."""
    pending, todo = [], list(argument_lists)
    try:
        while todo or pending:
            while todo and len(pending) < window:
                pending.append(remote.remote(*todo.pop(0)))
            done, pending = ray.wait(pending, num_returns=1)
            on_result(_result(ray, done[0]))
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


def render_frame_pixels(jobs, address: str | None, *, gpu: int = 0, gpus_per_task: float = 1.0,
                        passes: str = "auto", on_frame=None) -> int:
    """Render jobs [(index, scene)] as Ray tasks that return their 8-bit RGB, a bounded number in flight
    (the driver holds only those frames); on_frame((index, pixels, pid, device)) as each arrives, in
    any order. Returns the frames rendered."""
    ray, started = connect(address)
    count = []
    try:
        options = task_options(ray, gpus_per_task)
        remote = ray.remote(frame_pixels_task).options(**options)
        window = TILES_IN_FLIGHT_PER_SLOT * slots(ray, options)
        _stream(ray, remote, [(index, scene, gpu, passes) for index, scene in jobs], window,
                lambda result: (count.append(1), on_frame and on_frame(result)))
    finally:
        if started:
            ray.shutdown()
    return len(count)


def render_poster_tiles(scene, rects, writer, address: str | None, *, gpu: int = 0, gpus_per_task: float = 1.0,
                        passes: str = "auto", progress=None) -> str:
    """Render the poster's tiles as Ray tasks into `writer` (a PosterWriter), a bounded number in flight;
    progress(result) per tile, result = (rect, pixels, pid, device). Returns the first worker's device."""
    ray, started = connect(address)
    devices, pending, todo = [], [], list(rects)
    try:
        options = task_options(ray, gpus_per_task)
        remote = ray.remote(tile_task).options(**options)
        window = TILES_IN_FLIGHT_PER_SLOT * slots(ray, options)
        scene_ref = ray.put(scene)
        while todo or pending:
            while todo and len(pending) < window:
                pending.append(remote.remote(scene_ref, todo.pop(0), writer.fmt, gpu, passes))
            done, pending = ray.wait(pending, num_returns=1)
            try:
                rect, pixels, pid, device = ray.get(done[0])
            except ray.exceptions.RayError as e:
                text = str(e).strip().splitlines()
                raise UserError(f"a Ray task failed: {text[-1] if text else type(e).__name__}") from None
            writer.add(rect, pixels)
            devices.append(device)
            if progress is not None:
                progress((rect, pixels, pid, device))
    finally:
        for ref in pending:   # interrupted or failed: stop the rest
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
    return devices[0] if devices else "?"
