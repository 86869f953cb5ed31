"""DE evaluations per pixel (all passes) of the four scenes at 960 x 960: classic, accel3 at riding
factor 1 and 0.8, accel5 at 0.8. A GPU-independent work count (made on llvmpipe for
bench/results/de-per-pixel-960-llvmpipe.json). Usage: python bench/de_per_pixel.py OUT.json"""
import dataclasses, json, sys
from app.gl import headless_context
from app.renderer import Renderer
from app.params import load_scene
ctx = headless_context(0)
r = Renderer(ctx, 960, 960, count_de_evaluations=True)
out = {}
for name in ("front", "back", "broccolis", "cave"):
    s0 = dataclasses.replace(load_scene(name), width=960, height=960)
    for m, b, k in (("classic", 3, 0.8), ("accel", 3, 1.0), ("accel", 3, 0.8), ("accel", 5, 0.8)):
        s = dataclasses.replace(s0, method=m, params=dataclasses.replace(s0.params, riding_factor=k, block=b))
        r.render(s); f = r.read()
        label = "classic" if m == "classic" else f"accel{b}@{k:g}"
        out[f"{name} {label}"] = sum(f.de_evaluations.values()) / 960 / 960
        print(name, label, round(out[f"{name} {label}"], 1), flush=True)
json.dump(out, open(sys.argv[1], "w"), indent=1)
