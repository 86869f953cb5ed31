"""Does every double program variant compile on this GPU's driver? (issue 13 on NVIDIA: its compiler
refuses implicit double -> float conversions, error C7011, where a driver may be laxer.)

    python bench/double_compile.py OUT_DIR [--gpu N]

Builds, in double, the programs of every combination the renderer can ask for (passes fragment and
compute, shadow bundles once; classic, accel3, accel5; shadows on and off; each look feature; each AO term, exhausted-ray
rule and hit refinement; iterations fixed or a uniform; DE counting on and off) and writes
OUT_DIR/double-compile.json (the driver, how many distinct programs compiled, every failure with its
log) and a one-line summary on stdout. Exit status 1 where any failed.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.gpu.context import describe, headless_context  # noqa: E402
from app.gpu.renderer import Renderer  # noqa: E402
from app.gpu.shaders import ShaderError  # noqa: E402
from app.model import shading  # noqa: E402
from app.model.look import Look  # noqa: E402
from app.model.params import load_scene  # noqa: E402


def scenes():
    """Every scene variant that changes a double program's defines."""
    base = load_scene("zoom-9")
    for (method, block), shadows, (trap, soft, srgb), ao, exhausted, refine in itertools.product(
            (("classic", 3), ("accel", 3), ("accel", 5)), (False, True), itertools.product((False, True), repeat=3),
            shading.AO_MODES, shading.EXHAUSTED_RULES, (False, True)):
        yield dataclasses.replace(base, method=method, shadows=shadows, ao=ao, exhausted=exhausted,
                                  refine_hits=refine, look=Look(orbit_trap=trap, soft_shadows=soft, srgb=srgb),
                                  params=dataclasses.replace(base.params, block=block))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--gpu", type=int, default=0)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    ctx = headless_context(args.gpu)
    failures, compiled = {}, 0
    # double builds march shadow bundles wherever a scene has shadows (pass_programs.marches_bundles)
    builds = list(itertools.product(("compute", "fragment"), (False, True), (True, False)))
    for done, (passes, counting, fixed) in enumerate(builds, 1):
        r = Renderer(ctx, 15, 15, passes=passes, count_de_evaluations=counting, fixed_iterations=fixed,
                     precision="double")
        for scene in scenes():
            try:
                r.programs_for(scene)
            except ShaderError as e:
                failures.setdefault(str(e).splitlines()[0], {"passes": passes, "counting": counting,
                                                            "fixed_iterations": fixed, "log": str(e)})
        compiled += len(r._programs)
        r.release()
        data = {"device": describe(ctx), "programs_compiled": compiled, "builds_done": done, "builds": len(builds),
                "failures": list(failures.values())}
        (args.out / "double-compile.json").write_text(json.dumps(data, indent=1) + "\n")   # after every build: a cap keeps it
    print(f"double build on {data['device']}: {compiled} programs compiled, {len(failures)} distinct failures"
          + "".join(f"\n  {k}" for k in failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
