"""bench/targets.py: each target read from a results folder, met or not, with how far."""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))

import targets  # noqa: E402


def row(scene, method, ms, de, **kw):
    passes = method.split("/")[1] if method.count("/") >= 2 else "compute"
    return {"scene": scene, "method": method, "passes": passes, "de": "auto", "shadows": kw.pop("shadows", True),
            "total_ms": {"median": ms, "n": 10 if ms else 0}, "de_per_pixel": {"total": de}, **kw}


def write(folder, name, configurations):
    (folder / name).write_text(json.dumps({"gpu": {"renderer": "Test GPU", "version": "4.6"}, "configurations": configurations}))


def test_targets_say_met_or_how_far(tmp_path, capsys):
    write(tmp_path, "table-4k.json", [row("front", "accel3/plain", 1.6, 6.0), row("cave", "accel3/plain", 8.0, 29.0),
                                       row("back", "accel3/plain", None, 6.0)])   # no GPU time: left out
    write(tmp_path, "table-960.json", [
        row("front", "classic/compute/auto", 0.60, 20.0, ceiling_fraction={"ceiling": 0.3}),
        row("front", "accel3/compute/auto", 0.20, 6.0, ceiling_fraction={"ceiling": 0.6},
            error_vs_thesis_path={"hit_mask_disagreement_pct": 0.05, "flip": 0.004})])
    (tmp_path / "shadow-rays-diff.md").write_text("front, riding: 0 hit pixels darker, 3 lighter, of 1000; 2 of 500 lit "
                                                  "pixels darker (0.400 % of lit pixels changed)\n")
    write(tmp_path, "front-float-960.json", [row("front", "accel3", 0.5, 9.0)])
    write(tmp_path, "front-double-960.json", [row("front", "accel3", 2.5, 9.0)])
    sys.argv = ["targets.py", str(tmp_path)]
    assert targets.main() == 0
    text = capsys.readouterr().out
    assert "Test GPU" in text
    assert "| 3840 x 2160 with shadows >= 500 fps, front | 625 fps (1.600 ms) | yes |" in text
    assert "| 3840 x 2160 with shadows >= 500 fps, cave | 125 fps (8.000 ms) | no: 4.00x too slow |" in text
    assert ", back |" not in text
    assert "accel3 >= 2.0x classic | 3.00x (1 of 4 scenes) | yes |" in text
    assert "DE/px accel3 <= 0.5x classic | 0.30x | yes |" in text
    assert "50 % of the ceiling, compute passes | 30-60 % | no |" in text
    assert "masks differ on <= 0.050 %, FLIP 0.0040 | yes |" in text
    assert "| riding shadow rays change <= 0.1 % of lit pixels (light 0's shadow) | 0.400 % | no |" in text
    assert "double <= 4x float | 5.00x (0.500 -> 2.500 ms) | no |" in text


def test_a_missing_folder_is_one_line(tmp_path, capsys):
    sys.argv = ["targets.py", str(tmp_path / "none")]
    assert targets.main() == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_rows_are_found_by_their_fields_whatever_their_labels(tmp_path, capsys):
    """bench/run_gpu_quick.sh runs one DE, so its labels carry no /auto tag: the rows are the same."""
    write(tmp_path, "table-960.json", [row("cave", "classic/compute", 1.0, 50.0, shadows=False),
                                       row("cave", "accel3/compute", 0.5, 15.0, shadows=False)])
    sys.argv = ["targets.py", str(tmp_path)]
    assert targets.main() == 0
    text = capsys.readouterr().out
    assert "shadows off: accel3 >= 2.5x classic | 2.00x (1 of 4 scenes) | no |" in text
    assert "shadows off: DE/px accel3 <= 0.4x classic | 0.30x | yes |" in text
