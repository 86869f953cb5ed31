"""`--ray`: frames and poster tiles over a local Ray cluster of 2 CPU workers (llvmpipe in each) give the
same files as one process, byte for byte, also when a worker is killed mid-run; render and view never
import Ray."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from app.cli import commands as cli
from app.output import distributed
from app.output.animate import frame_name
from app.cli import main
from app.model.look import THESIS
from app.output.path import Flight, load_path
from helpers import ROOT



@pytest.fixture(scope="module")
def cluster():
    ray = distributed.start(num_cpus=2)
    assert ray.cluster_resources()["CPU"] == 2 and "GPU" not in ray.cluster_resources()
    yield ray
    ray.shutdown()


def flight_file(folder: Path, size=(32, 32), **params) -> Path:
    """A 12-frame flight (keyframe timing, 12 fps) past the front of the bulb."""
    d = {"scene": "front", "width": size[0], "height": size[1], "timing": "keyframes", "keyframes": [
        {"camera": {"eye": [0, -3, 1], "target": [0, 0, 0], "up": [0, 0, 1]}, "params": params, "time": 0},
        {"camera": {"eye": [1.8, -2.0, 0.8], "target": [0, 0, 0], "up": [0, 0, 1], "fov": 38},
         "params": {"power": 7.5}, "time": 11 / 12}]}
    path = folder / "flight.json"
    path.write_text(json.dumps(d))
    return path


def frame_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("frame-*.png"))}


def test_a_ray_flight_equals_the_single_process_frames(cluster, tmp_path, capsys):
    path = flight_file(tmp_path)
    assert main(["animate", str(path), "--fps", "12", "--out", str(tmp_path / "one")]) == 0
    assert main(["animate", str(path), "--fps", "12", "--out", str(tmp_path / "ray"), "--ray"]) == 0
    assert "rendered 12 frames" in capsys.readouterr().out
    one, ray = frame_bytes(tmp_path / "one"), frame_bytes(tmp_path / "ray")
    assert len(one) == 12 and one == ray
    assert not list((tmp_path / "ray").glob(".*"))
    # resume through Ray too: a deleted frame is the only one rendered again
    (tmp_path / "ray" / frame_name(5, 12, "png")).unlink()
    assert main(["animate", str(path), "--fps", "12", "--out", str(tmp_path / "ray"), "--ray"]) == 0
    assert "rendered 1 frames" in capsys.readouterr().out and frame_bytes(tmp_path / "ray") == one


def test_a_ray_poster_equals_the_untiled_render(cluster, tmp_path, capsys):
    """Also when it resumes from a checkpoint (here: two of its six tiles, cut from the untiled render)."""
    import numpy as np
    from app.output.images import read_image
    from app.output.poster import TileStore, poster_settings

    base = ["render", "--scene", "cave", "--width", "90", "--height", "60"]
    assert main([*base, "--out", str(tmp_path / "whole.png")]) == 0
    assert main([*base, "--tile", "30x30", "--ray", "--out", str(tmp_path / "ray.png")]) == 0
    assert (tmp_path / "ray.png").read_bytes() == (tmp_path / "whole.png").read_bytes()
    argv = [*base, "--tile", "30x30", "--ray", "--out", str(tmp_path / "resumed.png")]
    scene = cli.scene_from_args(cli.build_parser(argv).parse_args(argv))
    store = TileStore.open(tmp_path / "resumed.png", poster_settings(scene, (30, 30), "png"))
    whole = np.asarray(read_image(tmp_path / "whole.png")[0] * 255.0 + 0.5, np.uint8)
    for x0, y0 in ((30, 0), (0, 30)):
        store.save((x0, y0, x0 + 30, y0 + 30), whole[y0:y0 + 30, x0:x0 + 30])
    store.release()
    capsys.readouterr()
    assert main(argv) == 0
    out = capsys.readouterr()
    assert "2 of 6 tiles are done" in out.err and "6 tiles of 30x30, 2 of them from the checkpoint" in out.out
    assert (tmp_path / "resumed.png").read_bytes() == (tmp_path / "whole.png").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ray.png", "resumed.png", "whole.png"]


def test_a_killed_worker_loses_no_frame_and_no_tile(cluster, tmp_path):
    """SIGKILL to the worker that delivered the first frame, while it renders its next (frames of about
    0.2 s, so that it is busy): its task runs again on a new worker, every frame is there once,
    identical to one process."""
    path = flight_file(tmp_path, size=(192, 192), steps=400, iterations=30, alpha=1e-5)
    # the thesis look, which the scenes handed to render_frames below are given (PNGs carry the scene)
    assert main(["animate", str(path), "--fps", "12", "--out", str(tmp_path / "one"), "--look", "thesis"]) == 0
    flight = Flight(load_path(path), 12)
    out = tmp_path / "ray"
    out.mkdir()
    jobs = [(k, dataclasses.replace(s, look=THESIS), out / frame_name(k, 12, "png"))
            for k, s in enumerate(flight.scenes())]
    results, killed = [], []

    def kill_first(result):
        results.append(result)
        if not killed:
            killed.append(result[1])
            os.kill(result[1], signal.SIGKILL)

    rendered = distributed.render_frames(jobs, None, progress=kill_first)
    assert sorted(r[0] for r in results) == list(range(12))       # one result per frame
    assert rendered == 12 and frame_bytes(out) == frame_bytes(tmp_path / "one")
    assert killed[0] not in {r[1] for r in results[1:]}             # the killed worker delivered no more
    assert len({r[1] for r in results}) >= 3                        # a new worker took its place

    # a poster the same way
    from app.output.poster import PosterWriter, tile_grid
    argv = ["render", "--scene", "front", "--width", "120", "--height", "90", "--out", str(tmp_path / "whole.png")]
    assert main(argv) == 0
    scene = cli.scene_from_args(cli.build_parser().parse_args(argv))
    writer = PosterWriter(tmp_path / "poster.png", scene, (30, 30), {"mandelbulb:scene": scene.to_json()})
    killed.clear()
    distributed.render_poster_tiles(scene, tile_grid(120, 90, (30, 30)), writer, None,
                                    progress=lambda r: kill_first((None, r[2])))
    writer.close()
    assert (tmp_path / "poster.png").read_bytes() == (tmp_path / "whole.png").read_bytes()


def test_render_and_view_never_import_ray(tmp_path):
    code = ("import sys; from app.cli import commands as cli; from app.view import viewer; "
            "from app.output import animate, poster, path; cli.build_parser(); "
            f"assert cli.main(['render', '--width', '64', '--height', '40', '--tile', '30x30', '--out', "
            f"{str(tmp_path / 'p.png')!r}]) == 0; "
            "print('ray' in sys.modules, 'app.output.distributed' in sys.modules, viewer.__file__)")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    ray, distributed, viewer_file = r.stdout.strip().splitlines()[-1].split()
    assert (ray, distributed) == ("False", "False")
    assert Path(viewer_file).is_relative_to(ROOT)         # this checkout's modules, not an installed copy


def test_without_ray_installed_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    path = flight_file(tmp_path)
    assert main(["animate", str(path), "--fps", "12", "--out", str(tmp_path / "o"), "--ray"]) == 2
    assert capsys.readouterr().err == ("mandelbulb: error: --ray needs Ray: pip install -e '.[ray]' (or pip install "
                                       "'ray>=2.9')\n")


def test_a_ray_video_equals_the_single_process_video(cluster, tmp_path):
    """A video's frames as Ray tasks that return their pixels (arriving in any order): the same file."""
    path = flight_file(tmp_path)
    one, ray = tmp_path / "one.mp4", tmp_path / "ray.mp4"
    assert main(["animate", str(path), "--fps", "12", "--out", str(one)]) == 0
    assert main(["animate", str(path), "--fps", "12", "--out", str(ray), "--ray"]) == 0
    assert one.read_bytes() == ray.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flight.json", "one.mp4", "ray.mp4"]
