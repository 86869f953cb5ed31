"""Bad input never reaches a traceback: exit status 2, one stderr line `mandelbulb: error: ...`, no
file left behind, and no GL work (it is refused before a context is made; `no_gl` makes reaching GL
fail the test). The cases the issue lists, then the CLI and the scene loader fuzzed with hypothesis.
"""

import contextlib
import io
import json
import os
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app import errors
from app.measure.bench import markdown, measure, plot
from app.cli import main
from app.cli.commands import build_parser
from app.model.params import PARAMETERS, ParameterError, load_scene, parse_vector

FUZZ = settings(max_examples=300, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


class GLReached(Exception):
    """Raised where a bad input got as far as creating a GL context."""


@pytest.fixture
def no_gl(monkeypatch):
    def refuse(*args, **kwargs):
        raise GLReached("bad input reached GL work")
    monkeypatch.setattr("app.gpu.context.headless_context", refuse)


def run(argv) -> tuple[int, list[str]]:
    """main(argv) in-process; (exit status, stderr lines). A traceback propagates and fails the test."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    return code, err.getvalue().splitlines()


def assert_refused(argv, folder: Path, needle: str = "") -> str:
    before = sorted(os.listdir(folder))
    code, lines = run(argv)
    assert code == 2, (argv, lines)
    assert len(lines) == 1 and lines[0].startswith("mandelbulb: error: "), lines
    assert needle in lines[0], lines
    assert sorted(os.listdir(folder)) == before, "a file was left behind"
    for internal in ("__init__", "Traceback", "unexpected keyword", "object is not", "Errno"):
        assert internal not in lines[0], lines[0]
    return lines[0]


def scene_file(folder: Path, content, name="s.json") -> str:
    path = folder / name
    path.write_bytes(content if isinstance(content, bytes) else json.dumps(content).encode())
    return str(path)


def front() -> dict:
    return json.loads(json.dumps(load_scene("front").to_dict()))


def render_argv(out_dir: Path, *extra, out="o.png"):
    return ["render", "--width", "8", "--height", "8", "--out", str(out_dir / out), *extra]


# -- the cases -----------------------------------------------------------------------------
def test_a_scene_file_that_is_not_utf8(tmp_path, no_gl):
    bad = scene_file(tmp_path, b'{"name": "\xff\xfe"}', "bin.json")
    out = tmp_path / "out"
    out.mkdir()
    assert_refused(render_argv(out, "--scene", bad), out, "not UTF-8 text")
    assert_refused(render_argv(out, "--scene", sys.executable), out, "not UTF-8 text")   # the issue's /bin/ls


def test_an_output_name_over_255_bytes_and_a_path_of_thousands(tmp_path, no_gl):
    assert_refused(render_argv(tmp_path, out="a" * 300 + ".png"), tmp_path, "at most 255")
    assert_refused(render_argv(tmp_path, out="/".join(["d"] * 3000) + ".png"), tmp_path, "too long")


def test_a_scene_nested_100000_deep(tmp_path, no_gl):
    out = tmp_path / "out"
    out.mkdir()
    deep = scene_file(tmp_path, b"[" * 100_000 + b"]" * 100_000)
    assert_refused(render_argv(out, "--scene", deep), out, "nested too deeply")
    inner = scene_file(tmp_path, b'{"params": {"steps": ' + b"[" * 900 + b"]" * 900 + b"}}", "inner.json")
    assert_refused(render_argv(out, "--scene", inner), out, "steps must be a number")


def test_a_legal_name_of_250_bytes_is_written_and_leaves_no_temporary_file(tmp_path, capsys):
    """The temporary name no longer grows with the target's: a 246 .. 255 byte name failed after rendering."""
    name = "n" * 251 + ".png"
    assert main(render_argv(tmp_path, out=name)) == 0
    assert sorted(os.listdir(tmp_path)) == [name]
    capsys.readouterr()


@pytest.mark.parametrize("change,needle", [
    (lambda d: d["lights"][0].update(glow=1), "unknown key 'glow' in light 1"),
    (lambda d: d.update(lights=[]), "exactly 3 lights"),
    (lambda d: d["lights"][1].pop("color"), "light 2 needs color"),
    (lambda d: d["lights"].__setitem__(2, 5), "light 3 must be a JSON object"),
    (lambda d: d["params"].update(steps=True), "steps must be a number, got True"),
    (lambda d: d["params"].update(alpha="0.001"), "alpha must be a number"),
    (lambda d: d["camera"].update(fov=True), "camera fov must be a number"),
    (lambda d: d["camera"]["eye"].__setitem__(0, True), "camera eye must be a number"),
    (lambda d: d["lights"][0]["color"].__setitem__(1, False), "light 1 color must be a number"),
    (lambda d: d.update(width=True), "width must be an integer"),
    (lambda d: d.update(shadows=1), "shadows must be true or false"),
    (lambda d: d["params"].update(sharpness=2), "unknown key 'sharpness' in params (known: steps"),
    (lambda d: d["camera"].update(zoom=2), "unknown key 'zoom' in camera"),
    (lambda d: d.update(camera=[1, 2]), "camera must be a JSON object"),
    (lambda d: d.update(name="../../x"), "cannot name a file"),
    (lambda d: d.update(method=["accel"]), "method must be a string"),
])
def test_scene_files_refuse_what_they_should(tmp_path, no_gl, change, needle):
    """Unknown keys inside a light, an empty light list, `true` for a number, and messages in the
    scene's terms, never Python's ("RenderParams.got an unexpected keyword argument")."""
    d = front()
    change(d)
    out = tmp_path / "out"
    out.mkdir()
    assert_refused(render_argv(out, "--scene", scene_file(tmp_path, d)), out, needle)


def test_a_read_only_folder_is_found_before_rendering(tmp_path, no_gl):
    """/sys takes no new file, also for root (a chmod'ed folder would not stop root)."""
    assert_refused(["render", "--width", "8", "--height", "8", "--out", "/sys/x.png"], tmp_path, "Permission denied")
    assert_refused(["bench", "--scenes", "front", "--out", "/sys/x.json"], tmp_path, "Permission denied")
    assert_refused(["stress", "--out", "/sys/x.json"], tmp_path, "Permission denied")


def test_a_path_through_a_file_names_the_file(tmp_path, no_gl):
    """--out ro/a.png/b.png where ro/a.png is a file: the message says that it is a file (not that a
    folder does not exist), also deeper down and for a link to nothing; bench and stress say the same."""
    (tmp_path / "a.png").write_bytes(b"x")
    (tmp_path / "gone").symlink_to(tmp_path / "nothing-here")
    for out in ("a.png/b.png", "a.png/c/b.png"):
        line = assert_refused(render_argv(tmp_path, out=out), tmp_path, "a.png' is a file, not a folder")
        assert "does not exist" not in line
    assert_refused(render_argv(tmp_path, out="gone/b.png"), tmp_path, "is a link to nothing")
    assert_refused(render_argv(tmp_path, out="no/b.png"), tmp_path, "folder")
    assert_refused(["bench", "--scenes", "front", "--out", str(tmp_path / "a.png" / "x.json")], tmp_path,
                   "is a file, not a folder")
    assert_refused(["stress", "--out", str(tmp_path / "a.png" / "x.json")], tmp_path, "is a file, not a folder")


def test_sweep_without_matplotlib_says_so_before_measuring(tmp_path, no_gl, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    argv = ["bench", "--sweep", "--scenes", "front", "--width", "8", "--height", "8", "--frames", "1",
            "--out", str(tmp_path / "s.json")]
    assert_refused(argv, tmp_path, "needs matplotlib")


def test_the_sweep_json_is_written_before_the_plot(tmp_path, monkeypatch, capsys):
    def failing_plot(*args, **kwargs):
        raise errors.UserError("the plot failed")
    monkeypatch.setattr(plot, "write_plot", failing_plot)
    monkeypatch.setattr(plot, "pyplot", lambda: None)     # CI installs no matplotlib; the plot is faked anyway
    out = tmp_path / "s.json"
    assert main(["bench", "--sweep", "--scenes", "front", "--width", "8", "--height", "8", "--frames", "1",
                 "--sweep-alpha", "0.01", "--sweep-steps", "30", "--sweep-iterations", "6", "--methods", "classic",
                 "--cost", "de", "--error", "depth_median", "--out", str(out)]) == 2
    assert "the plot failed" in capsys.readouterr().err
    assert json.loads(out.read_text())["sweep"]["points"]


def test_the_bench_markdown_names_its_clocks():
    """classic has a GPU time, accel's pass 2 timer was garbage (llvmpipe): accel's GPU cells are "-",
    its speed-up is wall against wall only, never classic's GPU ms against accel's wall ms."""
    def spread(median):
        return {"median": median, "q1": median, "q3": median, "min": median, "max": median,
                "n": 0 if median is None else 3}
    classic = {"total_ms": spread(10.0), "wall_ms": spread(12.0)}
    accel = {"total_ms": spread(None), "wall_ms": spread(6.0)}
    assert measure.speedup_on("gpu", classic, accel) is None
    assert measure.speedup_on("wall", classic, accel) == pytest.approx(100.0)
    err = {"hit_mask_disagreement_pct": 0.0, "depth_rel_error_median": 0.0, "depth_rel_error_p99": 0.0,
           "flip": 0.0, "flip_lighting": 0.0, "psnr_db": 40.0}
    rows = [{"scene": "front", "shadows": True, "method": m, **t, "ms": t["total_ms"] if m == "classic" else t["wall_ms"],
             "ms_source": "gpu" if m == "classic" else "wall", "fps": None,
             "passes_ms": {"pass3": spread(1.0)}, "de_per_pixel": {"total": 10.0}, "error_vs_reference": err,
             "speedup_vs_classic_gpu_pct": measure.speedup_on("gpu", classic, t),
             "speedup_vs_classic_wall_pct": measure.speedup_on("wall", classic, t)}
            for m, t in (("classic", classic), ("accel3", accel))]
    text = markdown.table_markdown({"configurations": rows})
    accel_row = next(line for line in text.splitlines() if line.startswith("| front | yes | accel3 |"))
    cells = [c.strip() for c in accel_row.strip("|").split("|")]
    header = [c.strip() for c in text.splitlines()[2].strip("|").split("|")]
    row = dict(zip(header, cells))
    assert row["GPU ms/frame"] == "-" and row["wall ms/frame"] == "6.000" and row["pass2 GPU ms"] == "-"
    assert row["speed-up vs classic, GPU"] == "-" and row["speed-up vs classic, wall"] == "+100.0%"
    assert "Clocks: GPU = GL timer queries" in text


# -- fuzzing -----------------------------------------------------------------------------------------
def _not_a_number(text: str) -> bool:
    try:
        float(text)
        return False
    except ValueError:
        return True


def _not_a_vector(text: str) -> bool:
    try:
        parse_vector(text, "v")
        return False
    except ParameterError:
        return True


NOT_A_NUMBER = st.text(max_size=12).filter(_not_a_number)
NOT_A_VECTOR = st.text(max_size=12).filter(_not_a_vector)
WRONG_JSON = st.one_of(st.booleans(), st.none(), st.text(max_size=8), st.lists(st.integers(), max_size=2),
                       st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


def _bad_number(low, high, integer):
    out_of_range = st.one_of(st.floats(max_value=low, exclude_max=True, allow_nan=False),
                             st.floats(min_value=high, exclude_min=True, allow_nan=False),
                             st.sampled_from([float("nan"), float("inf"), -float("inf")]))
    bad = [out_of_range, WRONG_JSON]
    if integer:
        bad.append(st.floats(min_value=low + 0.01, max_value=high - 0.01).filter(lambda x: x != int(x)))
    return st.one_of(*bad)


def _bad_vector():
    return st.one_of(WRONG_JSON, st.lists(st.floats(-5, 5), max_size=5).filter(lambda v: len(v) != 3),
                     st.tuples(st.floats(-5, 5), st.sampled_from([float("nan"), float("inf"), True, "1", None]),
                               st.floats(-5, 5)).map(list))


@st.composite
def bad_scenes(draw):
    """A valid scene (front) with exactly one thing made wrong; or a file that is no scene at all."""
    d = front()
    kind = draw(st.sampled_from(["param", "camera", "light", "lights", "top", "unknown", "file"]))
    if kind == "param":
        name = draw(st.sampled_from(sorted(PARAMETERS)))
        spec = PARAMETERS[name]
        d["params"][name] = draw(_bad_number(spec.low, spec.high, spec.kind is int) if name != "block"
                                 else st.one_of(st.sampled_from([1, 2, 4, 6, 3.5]), WRONG_JSON))
    elif kind == "camera":
        key = draw(st.sampled_from(["eye", "target", "up", "fov"]))
        d["camera"][key] = draw(_bad_number(0.0, 179.0, False).filter(lambda x: x != 0.0) if key == "fov"
                                else _bad_vector())
    elif kind == "light":
        k, key = draw(st.integers(0, 2)), draw(st.sampled_from(["position", "color", None]))
        if key is None:
            d["lights"][k] = draw(st.one_of(WRONG_JSON, st.just({"position": [1, 2, 3]})))
        else:
            d["lights"][k][key] = draw(_bad_vector())
    elif kind == "lights":
        d["lights"] = draw(st.one_of(WRONG_JSON.filter(lambda v: not isinstance(v, list) or len(v) != 3),
                                     st.integers(0, 5).filter(lambda n: n != 3).map(lambda n: d["lights"][:1] * n)))
    elif kind == "top":
        key = draw(st.sampled_from(["method", "shadows", "width", "height", "name", "camera", "params"]))
        d[key] = draw({"method": st.one_of(st.text(max_size=8).filter(lambda m: m not in ("classic", "accel")),
                                           st.integers()),
                       "shadows": st.one_of(st.integers(), st.text(max_size=5), st.none()),
                       "width": _bad_number(1, 16384, True), "height": _bad_number(1, 16384, True),
                       "name": st.one_of(st.integers(), st.sampled_from(["", "a/b", "..", "x\\y"])),
                       "camera": st.one_of(st.integers(), st.text(max_size=4), st.lists(st.integers(), max_size=2)),
                       "params": st.one_of(st.integers(), st.text(max_size=4))}[key])
    elif kind == "unknown":
        where = draw(st.sampled_from(["top", "camera", "params", "light"]))
        key = draw(st.text(min_size=1, max_size=8).filter(lambda k: k not in d and k not in d["camera"]
                                                          and k not in d["params"] and k not in ("position", "color")))
        target = {"top": d, "camera": d["camera"], "params": d["params"], "light": d["lights"][0]}[where]
        target[key] = 1
    else:
        return draw(st.one_of(st.binary(max_size=40).filter(lambda b: _not_json_object(b)),
                              st.text(max_size=20).map(str.encode).filter(lambda b: _not_json_object(b)),
                              st.integers(1000, 3000).map(lambda n: b"[" * n + b"]" * n)))
    return json.dumps(d).encode()


def _not_json_object(data: bytes) -> bool:
    try:
        return not isinstance(json.loads(data.decode("utf-8")), dict)
    except (UnicodeDecodeError, ValueError, RecursionError):
        return True


@FUZZ
@given(content=bad_scenes())
def test_fuzz_the_scene_loader(no_gl, content):
    with tempfile.TemporaryDirectory() as scenes, tempfile.TemporaryDirectory() as out:
        path = scene_file(Path(scenes), content)
        assert_refused(render_argv(Path(out), "--scene", path), Path(out))


def _bad_flag():
    numeric = [st.tuples(st.just("--" + n.replace("_", "-")),
                         st.one_of(NOT_A_NUMBER, _bad_number(p.low, p.high, p.kind is int).map(repr)))
               for n, p in PARAMETERS.items() if n != "block"]
    return st.one_of(
        *numeric,
        st.tuples(st.just("--block"), st.sampled_from(["1", "2", "4", "6", "3.5", "x"])),
        st.tuples(st.sampled_from(["--eye", "--target", "--up"]),
                  st.one_of(NOT_A_VECTOR, st.lists(st.floats(-9, 9).map(repr), max_size=5)
                            .filter(lambda v: len(v) != 3).map(",".join))),
        st.tuples(st.just("--fov"), st.one_of(NOT_A_NUMBER, st.floats(179.0, exclude_min=True).map(repr),
                                              st.floats(max_value=0.0).map(repr))),
        st.tuples(st.sampled_from(["--width", "--height"]),
                  st.one_of(NOT_A_NUMBER, st.integers(max_value=0).map(str), st.integers(16385).map(str))),
        st.tuples(st.just("--method"), st.text(max_size=8).filter(lambda m: m not in ("classic", "accel"))),
        st.tuples(st.just("--scene"), st.text(alphabet="abcxyz_", min_size=1, max_size=10)
                  .filter(lambda n: n not in ("front", "back", "cave", "broccolis"))),
        st.tuples(st.just("--out"), st.one_of(st.text(alphabet="abc.", max_size=8).filter(
            lambda n: not n.lower().endswith((".png", ".exr"))), st.integers(256, 400).map(lambda n: "f" * n + ".png"))),
        st.tuples(st.text(alphabet="abcdefgh-", min_size=3, max_size=10).filter(
            lambda f: f.startswith("--") and f.strip("-") and f[2:] not in _FLAG_PREFIXES), st.just("1")),
    )


def _render_flags() -> list[str]:
    sub = next(a for a in build_parser()._subparsers._group_actions if a.choices)
    return [f for action in sub.choices["render"]._actions for f in action.option_strings if f.startswith("--")]


#: argparse takes an unambiguous prefix of a flag for the flag, so a made-up flag must be no prefix
_FLAG_PREFIXES = {flag[2:2 + k] for flag in _render_flags() for k in range(1, len(flag) - 1)}


@FUZZ
@given(flag=_bad_flag(), before=st.booleans())
def test_fuzz_the_command_line(no_gl, flag, before):
    """`mandelbulb render` with one bad flag among good ones (first or last)."""
    with tempfile.TemporaryDirectory() as out, contextlib.chdir(out):
        name, value = flag
        bad = [f"{name}={value}"] if value.startswith("-") else [name, value]
        good = {"--width": "8", "--height": "8", "--out": str(Path(out) / "o.png")}
        good = [x for k, v in good.items() if k != name for x in (k, v)]
        assert_refused(["render", *bad, *good] if before else ["render", *good, *bad], Path(out))


@FUZZ
@given(content=bad_scenes(), flag=st.one_of(
    st.tuples(st.just("--size"), st.one_of(NOT_A_NUMBER, st.integers(max_value=0).map(str),
                                          st.integers(4097).map(str))),
    st.tuples(st.just("--views"), st.one_of(NOT_A_NUMBER, st.integers(max_value=-1).map(str))),
    st.tuples(st.just("--big"), st.text(max_size=10).filter(lambda b: b.lower() != "none" and not _wxh(b)))))
def test_fuzz_bench_and_stress(no_gl, content, flag):
    """The other commands: `bench --scenes FILE` through the same loader, `stress` with a bad number."""
    with tempfile.TemporaryDirectory() as scenes, tempfile.TemporaryDirectory() as out, contextlib.chdir(out):
        path = scene_file(Path(scenes), content)
        assert_refused(["bench", "--scenes", f"front,{path}", "--width", "8", "--height", "8", "--no-flip"], Path(out))
        name, value = flag
        assert_refused(["stress", f"{name}={value}", "--out", str(Path(out) / "s.json")], Path(out))


def _wxh(text: str) -> bool:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
        return 1 <= min(w, h) and max(w, h) <= 16384
    except ValueError:
        return False


def test_a_bare_double_dash_is_no_value(tmp_path, no_gl):
    """`--method=--`: argparse (3.11) would store [] and render with the scene's method."""
    assert_refused(render_argv(tmp_path, "--method=--"), tmp_path, "--method")
