"""`mandelbulb bench --suite NAME` / `--list-suites` (app/measure/bench/suites.py, suite_run.py,
suite_cli.py): the declarations, a smoke run of small suites on llvmpipe into a results folder with
its manifest and archive, time caps, interrupts and the budget, and bad input as one line."""

import json
import os
import signal
import tarfile
import time

import pytest

from app.measure.bench import results_folder, suite_run
from app.measure.bench.stops import INTERRUPTED, TIME_CAP, run_stoppable
from app.measure.bench.suite_run import plan_suite, run_suite
from app.measure.bench.suites import SUITES, Measurement, Suite
from app.cli import main

MANIFEST_KEYS = {"suite", "date", "commit", "gpu", "driver", "command", "files"}


def test_list_suites_gives_every_suite_one_line(capsys):
    assert main(["bench", "--list-suites"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(SUITES)
    for line, suite in zip(lines, SUITES.values()):
        assert suite.what in line and all(m.name in line for m in suite.measurements)


def test_the_declarations_hang_together(tmp_path):
    """A measurement's name is one file, declared once; the gpu suite runs every measurement that
    needs a GPU (the others are counts and an image's error, which llvmpipe measures), and every
    bench measurement plans as the command line would take it."""
    by_name = {}
    for suite in SUITES.values():
        for m in suite.measurements:
            assert by_name.setdefault(m.name, m) is m, m.name
            assert m.kind in suite_run.BENCH_KINDS or m.kind in suite_run.KINDS, m.name
    gpu = SUITES["gpu"].measurements
    assert len(set(gpu)) == len(gpu)
    assert set(gpu) == {m for s in SUITES.values() if s.name != "gpu" for m in s.measurements if m.needs_gpu}
    for suite in SUITES.values():
        planned = plan_suite(suite, tmp_path)
        assert [p.name for p in planned] == [m.name for m in suite.measurements]


def test_a_suite_run_writes_a_folder_a_manifest_and_an_archive(tmp_path, capsys, monkeypatch):
    """The counts suite at 16 x 16: a JSON and a table per measurement, the manifest (commit from
    MANDELBULB_COMMIT), the targets, and an archive holding exactly the folder."""
    monkeypatch.setenv("MANDELBULB_COMMIT", "feedc0de")
    out, pack = tmp_path / "run", tmp_path / "run.tgz"
    assert main(["bench", "--suite", "counts", "--width", "16", "--height", "12", "--frames", "2",
                 "--out", str(out), "--pack", str(pack)]) == 0
    printed = capsys.readouterr().out
    manifest = json.loads((out / "manifest.json").read_text())
    assert MANIFEST_KEYS <= set(manifest)
    assert manifest["suite"] == "counts" and manifest["commit"] == "feedc0de" and manifest["complete"]
    assert "llvmpipe" in manifest["gpu"] and manifest["driver"]
    assert manifest["command"].startswith("mandelbulb bench --suite counts --out ")
    names = {m.name for m in SUITES["counts"].measurements}
    assert set(manifest["files"]) == {f"{n}{s}" for n in names for s in (".json", ".md")} | {"targets.md"}
    assert sorted(p.name for p in out.iterdir()) == sorted([*manifest["files"], "manifest.json"])
    for m in SUITES["counts"].measurements:
        data = json.loads((out / f"{m.name}.json").read_text())
        assert data["complete"] and data["size"] == [16, 12] and data["gpu"]["renderer"] == manifest["gpu"]
        counted = "de_per_pixel" if m.kind == "counts" else "shadow_de_per_pixel"
        assert data["rows"] and all((r[counted]["total"] if m.kind == "counts" else r[counted]) > 0
                                    for r in data["rows"])
    assert [r["status"] for r in manifest["measurements"]] == ["complete"] * len(names)
    with tarfile.open(pack) as tar:
        assert sorted(tar.getnames()) == sorted([out.name] + [f"{out.name}/{p.name}" for p in out.iterdir()])
        packed = json.load(tar.extractfile(f"{out.name}/manifest.json"))
    assert packed == manifest
    assert "| shadow DE evaluations per pixel of the shipped shadow rays" in printed
    assert (out / "targets.md").read_text().strip() in printed


def test_bench_measurements_write_the_tables_json(tmp_path):
    """A table and a sweep measurement in a suite go through bench's own machinery: their JSONs keep
    the table's and the sweep's keys (the results pages read them), and the markdown is beside."""
    table = Measurement("t", "a table", scenes=("front",), methods=("classic", "accel3"), shadows="on",
                        looks=("artist", "thesis"), ceiling=True)
    sweep = Measurement("s", "a sweep", kind="sweep", scenes=("front",), methods=("classic",), shadows="on",
                        options=("--sweep-alpha", "0.001,0.01", "--sweep-steps", "30", "--sweep-iterations", "8",
                                 "--cost", "de", "--error", "depth_median"))
    suite = Suite("tiny", "a table and a sweep", (table, sweep))
    folder = tmp_path / "run"
    folder.mkdir()
    from app.gpu.context import headless_context
    ctx = headless_context()
    planned = plan_suite(suite, folder, size=(16, 16), frames=1)
    manifest = {"suite": "tiny"}
    assert run_suite(ctx, suite, planned, folder, manifest)
    t = json.loads((folder / "t.json").read_text())
    assert {"configurations", "references", "skips", "ceiling", "complete", "gpu", "driver", "command"} <= set(t)
    assert t["complete"] and t["measurement"] == "t" and t["resolution"] == [16, 16]
    assert {(c["look"], c["method"]) for c in t["configurations"]} == {(lk, m) for lk in ("artist", "thesis")
                                                                         for m in ("classic", "accel3")}
    assert set(t["ceiling"]) == {"auto"} and t["command"][:2] == ["mandelbulb", "bench"]
    s = json.loads((folder / "s.json").read_text())
    assert {"configurations", "references", "settings", "sweep"} <= set(s) and s["mode"] == "sweep"
    assert {"points", "defaults", "error", "cost"} <= set(s["sweep"]) and len(s["sweep"]["points"]) == 2
    assert (folder / "t.md").read_text().startswith("## t\n") and "| front (artist) | yes | accel3 |" in \
        (folder / "t.md").read_text()
    assert (folder / "s.png").exists() and "s.png" in manifest["files"]
    assert all(r["status"] == "complete" and r["command"].startswith("mandelbulb bench --scenes front")
               for r in manifest["measurements"])


def _sleeper(rows_per_second: float = 50.0, stop_after: float | None = None):
    """A measurement kind that fills a row every 1 / rows_per_second s, forever or until stop_after s."""
    def measure(ctx, m, out):
        rows = out.setdefault("rows", [])
        started = time.monotonic()
        while stop_after is None or time.monotonic() - started < stop_after:
            time.sleep(1.0 / rows_per_second)
            rows.append({"n": len(rows)})
    return measure, lambda out: f"{len(out.get('rows', []))} rows"


def test_a_time_cap_stops_one_measurement_and_the_suite_goes_on(tmp_path, monkeypatch, gl_context):
    """A cap writes what the measurement had, marked incomplete, and the next measurement runs; a
    table stopped by its cap (four scenes at 16 x 16 in 1 s) keeps its finished rows."""
    monkeypatch.setitem(suite_run.KINDS, "sleep", _sleeper())
    monkeypatch.setitem(suite_run.KINDS, "quick", _sleeper(stop_after=0.1))
    suite = Suite("capped", "caps", (Measurement("endless", "never ends", kind="sleep", cap_s=0.5),
                                     Measurement("table", "a table", methods=("classic", "accel3", "accel5"),
                                                 flip=False, cap_s=1.0),
                                     Measurement("after", "ends by itself", kind="quick", cap_s=5.0)))
    folder = tmp_path / "run"
    folder.mkdir()
    manifest = {}
    started = time.monotonic()
    assert run_suite(gl_context, suite, plan_suite(suite, folder, size=(16, 16), frames=1), folder, manifest)
    assert time.monotonic() - started < 30
    endless = json.loads((folder / "endless.json").read_text())
    assert endless["complete"] is False and endless["stopped_by"] == TIME_CAP and 5 <= len(endless["rows"]) <= 26
    assert "**Incomplete**: time cap" in (folder / "endless.md").read_text()
    table = json.loads((folder / "table.json").read_text())
    planned_rows = len(suite.measurements[1].scenes) * 2 * 3
    assert table["complete"] is False and table["stopped_by"] == TIME_CAP
    assert len(table["configurations"]) < planned_rows and table["steps_done"] < table["steps_planned"]
    assert "**Incomplete**: stopped at its time cap" in (folder / "table.md").read_text()
    assert json.loads((folder / "after.json").read_text())["complete"]
    assert [r["status"] for r in manifest["measurements"]] == ["stopped: time cap", "stopped: time cap", "complete"]
    assert manifest["complete"] is False


def test_an_interrupt_ends_the_suite_and_says_what_was_not_run(tmp_path, monkeypatch, gl_context):
    """SIGTERM (as from `timeout`) in the middle of a measurement: it is written, marked interrupted,
    the suite runs nothing more, and the manifest marks the rest not run."""
    def terminated(ctx, m, out):
        out["rows"] = [{"n": 0}]
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
    monkeypatch.setitem(suite_run.KINDS, "term", (terminated, lambda out: "rows"))
    monkeypatch.setitem(suite_run.KINDS, "quick", _sleeper(stop_after=0.05))
    suite = Suite("stopped", "interrupt", (Measurement("first", "runs", kind="quick"),
                                           Measurement("second", "is interrupted", kind="term"),
                                           Measurement("third", "never runs", kind="quick")))
    folder = tmp_path / "run"
    folder.mkdir()
    manifest = {}
    assert not run_suite(gl_context, suite, plan_suite(suite, folder), folder, manifest)
    second = json.loads((folder / "second.json").read_text())
    assert second["stopped_by"] == INTERRUPTED and second["rows"] == [{"n": 0}]
    assert not (folder / "third.json").exists()
    assert [r["status"] for r in manifest["measurements"]] == ["complete", "stopped: interrupted",
                                                               "not run: the suite was interrupted"]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL or callable(signal.getsignal(signal.SIGTERM))


def test_a_budget_leaves_out_what_no_longer_fits(tmp_path, monkeypatch, gl_context):
    monkeypatch.setitem(suite_run.KINDS, "quick", _sleeper(stop_after=0.5))
    suite = Suite("budget", "budget", (Measurement("first", "runs", kind="quick", cap_s=10),
                                       Measurement("second", "does not fit", kind="quick", cap_s=10)),
                  budget_s=suite_run.MIN_CAP_S + 0.3)
    folder = tmp_path / "run"
    folder.mkdir()
    manifest = {}
    assert run_suite(gl_context, suite, plan_suite(suite, folder), folder, manifest)
    first, second = manifest["measurements"]
    assert first["status"] == "complete" and first["cap_s"] <= suite.budget_s
    assert second["status"].startswith("not run") and not (folder / "second.json").exists()


def test_run_stoppable_names_what_stopped_it():
    assert run_stoppable(lambda: None, 5.0) is None
    assert run_stoppable(lambda: time.sleep(5), 0.05) == TIME_CAP

    def interrupted():
        raise KeyboardInterrupt
    assert run_stoppable(interrupted) == INTERRUPTED
    assert signal.getsignal(signal.SIGALRM) in (signal.SIG_DFL, signal.SIG_IGN, None) \
        or not signal.getitimer(signal.ITIMER_REAL)[0]


def test_the_render_measurement_times_a_child_and_stops_it_at_the_cap(tmp_path):
    """`mandelbulb render` as a child process: its time, memory and report line; a cap SIGTERMs it."""
    from app.measure.bench.child_commands import measure_render
    still = Measurement("still", "a still", kind="render", scenes=("front",), size=(16, 16), samples=2)
    out = {}
    assert run_stoppable(lambda: measure_render(None, still, out), 60) is None
    (row,) = out["rows"]
    assert row["rc"] == 0 and row["seconds"] > row["render_seconds"] > 0 and row["max_rss_mib"] > 10
    assert row["report"].startswith("wrote ") and not row["stopped"]
    out = {}
    big = Measurement("poster", "a poster", kind="render", scenes=("front",), size=(4096, 4096), samples=4)
    assert run_stoppable(lambda: measure_render(None, big, out), 0.5) == TIME_CAP
    (row,) = out["rows"]
    assert row["stopped"] and row["rc"] != 0 and row["seconds"] < 0.5 + 10.0


def test_the_mesh_suite_runs_in_smoke_mode_at_a_small_resolution(tmp_path, capsys):
    """`bench --suite mesh --resolution 40`: each export a child whose time, memory, triangles and
    watertightness are in its row and its table; the issue's targets read from them; no file left behind."""
    out = tmp_path / "run"
    assert main(["bench", "--suite", "mesh", "--resolution", "40", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] and manifest["overrides"]["resolution"] == 40
    assert manifest["command"].endswith("--resolution 40")
    for name in ("mesh-1024", "mesh-2048"):
        data = json.loads((out / f"{name}.json").read_text())
        (row,) = data["rows"]
        assert data["complete"] and data["resolution"] == 40 and row["scene"] == "front"
        assert row["rc"] == 0 and row["watertight"] is True and row["triangles"] > 5000
        assert row["seconds"] > row["mesh_seconds"] > 0 and row["max_rss_mib"] > 10
        assert row["command"] == "mandelbulb mesh --scene front --resolution 40 --out front-40.stl"
        assert f"| front | 40 | {row['triangles']:,d} | yes |" in (out / f"{name}.md").read_text()
    assert "| `mandelbulb mesh` of front at 1024^3 to STL: 60 s | <= 60.0 s | issue 27 | mesh: mesh-1024 |" in printed
    assert "mesh: mesh-2048 | 1 (1: watertight) | met |" in printed


def test_only_runs_the_named_measurements_of_a_suite(tmp_path):
    out = tmp_path / "run"
    assert main(["bench", "--suite", "mesh", "--only", "mesh-2048", "--resolution", "24", "--out", str(out)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert [m["name"] for m in manifest["measurements"]] == ["mesh-2048"]
    assert (out / "mesh-2048.json").exists() and not (out / "mesh-1024.json").exists()
    assert manifest["command"].endswith("--resolution 24 --only mesh-2048")


def test_animate_measurement_times_the_stages_and_two_flights(gl_context):
    """The stages each on their own (times and rates that are there and positive, a PNG's size), then
    the short and the long flight to PNG frames and to a video, every frame of each written."""
    from app.measure.bench.outputs import FLIGHT_PATH, LONG_FLIGHT, flight_duration, measure_animate
    from app.output.path import Flight, load_path
    m = Measurement("animate", "a flight", kind="animate", size=(32, 18), frames=3)
    out = {}
    measure_animate(gl_context, m, out)
    short, long = (Flight(load_path(FLIGHT_PATH), k * 3 / flight_duration()).frame_count for k in (1, LONG_FLIGHT))
    assert [(r["flight"], r["output"], r["rc"], r["frames"]) for r in out["rows"]] == [
        ("short", "png", 0, short), ("short", "video", 0, short), ("long", "png", 0, long), ("long", "video", 0, long)]
    assert all(r["fps"] == pytest.approx(r["frames"] / r["seconds"]) for r in out["rows"])
    stages = out["stages"]
    for key in ("render_ms", "readback_ms", "png_encode_ms", "pool_fps", "video_encode_fps"):
        assert stages[key] > 0, key
    assert 32 * 18 * 3 // 20 < stages["png_bytes"] < 32 * 18 * 3 + 2000


@pytest.mark.parametrize("argv, message", [
    (["--suite", "nonesuch"], "unknown suite 'nonesuch'"),
    (["--suite", "counts", "--scenes", "front"], "--scenes does not go with it"),
    (["--suite", "counts", "--width", "16"], "needs both --width and --height"),
    (["--suite", "counts", "--pack", "x.zip"], "--pack must name a .tgz"),
    (["--pack", "x.tgz"], "--pack goes with --suite"),
    (["--resolution", "64"], "--resolution goes with --suite"),
    (["--suite", "mesh", "--resolution", "5"], "--resolution must be in [8, 4096]"),
    (["--suite", "mesh", "--only", "mesh-99"], "suite mesh has no measurement mesh-99 (it has mesh-1024, mesh-2048)"),
    (["--only", "mesh-1024"], "--only goes with --suite"),
    (["--suite", "poster", "--resolution", "64"], "suite poster exports no mesh"),
])
def test_bad_suite_input_is_one_line(argv, message, capsys):
    assert main(["bench", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_an_existing_out_or_pack_is_refused_before_measuring(tmp_path, capsys):
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken.tgz").write_text("")
    assert main(["bench", "--suite", "counts", "--out", str(tmp_path / "taken")]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["bench", "--suite", "counts", "--out", str(tmp_path / "new"),
                 "--pack", str(tmp_path / "taken.tgz")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "exists" in err and not (tmp_path / "new").exists()


def test_folders_are_named_by_date_and_gpu_and_never_reused(tmp_path):
    assert results_folder.gpu_slug("NVIDIA H100 80GB HBM3/PCIe/SSE2") == "h100"
    assert results_folder.gpu_slug("NVIDIA GeForce RTX 4090/PCIe/SSE2") == "rtx-4090"
    assert results_folder.gpu_slug("llvmpipe (LLVM 19.1.7, 256 bits)") == "llvmpipe"
    assert results_folder.gpu_slug(None) == "gpu"
    first = results_folder.new_folder(tmp_path, "2026-12-22", "h100")
    assert first.name == "2026-12-22-h100"
    first.mkdir()
    second = results_folder.new_folder(tmp_path, "2026-12-22", "h100")
    assert second.name == "2026-12-22-h100-2"
    second.mkdir()
    assert results_folder.new_folder(tmp_path, "2026-12-22", "h100").name == "2026-12-22-h100-3"


def test_the_commit_comes_from_the_flag_the_environment_or_git(monkeypatch):
    monkeypatch.setenv("MANDELBULB_COMMIT", "from-env")
    assert results_folder.commit_of("from-flag") == ("from-flag", None)
    assert results_folder.commit_of() == ("from-env", None)
    monkeypatch.delenv("MANDELBULB_COMMIT")
    commit, _ = results_folder.commit_of()
    assert commit == "unknown" or len(commit) == 40


def test_a_failing_measurement_is_recorded_and_the_suite_goes_on(tmp_path, monkeypatch, gl_context):
    def broken(ctx, m, out):
        raise RuntimeError("the probe broke")
    monkeypatch.setitem(suite_run.KINDS, "broken", (broken, lambda out: ""))
    monkeypatch.setitem(suite_run.KINDS, "quick", _sleeper(stop_after=0.05))
    suite = Suite("failing", "a failure", (Measurement("first", "fails", kind="broken"),
                                           Measurement("second", "runs", kind="quick")))
    folder = tmp_path / "run"
    folder.mkdir()
    manifest = {}
    assert run_suite(gl_context, suite, plan_suite(suite, folder), folder, manifest)
    first, second = manifest["measurements"]
    assert first["status"] == "failed: RuntimeError: the probe broke" and "Traceback" in first["traceback"]
    assert second["status"] == "complete" and manifest["complete"] is False


def test_the_flight_suite_smoke_run(tmp_path, capsys):
    """`bench --suite flight --width 320 --height 180 --frames 12` on llvmpipe: the viewer's flight and
    animate's measurement complete; animate's stages each timed, its short and long flights written in
    full to PNG frames and to a video, and the targets table reads the short flight's rows."""
    out = tmp_path / "run"
    assert main(["bench", "--suite", "flight", "--width", "320", "--height", "180", "--frames", "12",
                 "--out", str(out)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert [r["status"] for r in manifest["measurements"]] == ["complete", "complete"]
    data = json.loads((out / "animate.json").read_text())
    assert data["complete"] and (data["width"], data["height"]) == (320, 180)
    assert all(data["stages"][k] > 0 for k in ("render_ms", "readback_ms", "png_encode_ms", "pool_fps",
                                                  "video_encode_fps"))
    assert [(r["flight"], r["output"], r["rc"], r["frames"]) for r in data["rows"]] == [
        ("short", "png", 0, 13), ("short", "video", 0, 13), ("long", "png", 0, 49), ("long", "video", 0, 49)]
    short_png = data["rows"][0]["fps"]
    targets = (out / "targets.md").read_text()
    assert f"| {short_png:.1f} fps |" in targets
    assert "| short | png | 13 |" in (out / "animate.md").read_text()
