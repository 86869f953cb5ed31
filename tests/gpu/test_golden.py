"""Golden images: each scene x method x shadows at 64 x 64 against captures/golden/.

What a correct image looks like: the grey-beige Mandelbulb lit from the upper right (light 1),
bluish fill from the left, on a dark blue gradient; `front`/`back` show the whole bulb with
background around it, `broccolis` fills the frame with bulbous buds, `cave` looks into a crevice;
`box` is the Mandelbox of scale 2 from a corner, a cube of folded panels, lit from the same side.
With shadows, the buds cast hard shadows onto each other; accel images differ from classic ones
only by faint block-shaped changes of the step-count shading (Eq. 5.1).

Comparison: OpenImageIO's ImageBufAlgo.compare; a pixel fails where any channel differs by more
than FAIL_THRESHOLD, and the test fails where more than FAIL_PERCENT of the pixels fail.
Regenerate with `python -m pytest --regen-golden` (only then are files in captures/ written).
On failure, tests/_failures/ gets NAME.actual.png, NAME.expected.png and NAME.diff.png (x8).
"""


import numpy as np
import OpenImageIO as oiio
import pytest

from app.output.images import write_frame
from helpers import FAIL_PERCENT, FAIL_THRESHOLD, ROOT, render, small_scene

GOLDEN = ROOT / "captures" / "golden"
FAILURES = ROOT / "tests" / "_failures"
CASES = [(scene, method, block, shadows)
         for scene in ("front", "broccolis", "cave", "back", "box")
         for method, block in (("classic", 3), ("accel", 3), ("accel", 5))
         for shadows in (True, False)]


def case_name(scene, method, block, shadows):
    m = method if method == "classic" else f"accel{block}"
    return f"{scene}_{m}_{'shadows' if shadows else 'noshadows'}"


@pytest.mark.parametrize("case", CASES, ids=lambda c: case_name(*c))
def test_golden(gl_context, request, case):
    scene, method, block, shadows = case
    name = case_name(*case)
    frame = render(gl_context, small_scene(scene, (64, 64), method=method, block=block, shadows=shadows))
    check_golden(request, name, frame)


def check_golden(request, name, frame):
    """Compare `frame` with captures/golden/NAME.png (or write it under --regen-golden)."""
    size = frame.depth.size
    expected_path = GOLDEN / f"{name}.png"
    if request.config.getoption("--regen-golden"):
        GOLDEN.mkdir(parents=True, exist_ok=True)
        write_frame(frame, expected_path)
        return
    assert expected_path.exists(), f"no golden image {expected_path}; run pytest --regen-golden"
    FAILURES.mkdir(exist_ok=True)
    actual_path = FAILURES / f"{name}.actual.png"
    write_frame(frame, actual_path)
    actual, expected = oiio.ImageBuf(str(actual_path)), oiio.ImageBuf(str(expected_path))
    result = oiio.ImageBufAlgo.compare(actual, expected, FAIL_THRESHOLD, FAIL_THRESHOLD / 2)
    failed_percent = 100.0 * result.nfail / size
    if failed_percent > FAIL_PERCENT:
        diff = oiio.ImageBufAlgo.absdiff(actual, expected)
        diff = oiio.ImageBufAlgo.mul(diff, 8.0)
        diff.write(str(FAILURES / f"{name}.diff.png"))
        expected.write(str(FAILURES / f"{name}.expected.png"))
        pytest.fail(f"{name}: {failed_percent:.2f}% of pixels differ by > {FAIL_THRESHOLD:.4f} "
                    f"(max error {result.maxerror:.4f}); see {FAILURES}")
    actual_path.unlink()
    assert np.isfinite(result.meanerror)
