"""The README's riding-factor table: over 48 random 128 x 128 views, how often accel passes a surface
that classic shows, how often classic passes one that accel shows (the floor), and pass 1 + 2 DE
evaluations per pixel, for riding factors 1, 0.9, 0.8, 0.75. Usage: python bench/riding_factor.py"""
import dataclasses, json
from app import stress
from app.gl import headless_context
from app.renderer import Renderer
ctx = headless_context(0)
r = Renderer(ctx, 128, 128, count_de_evaluations=True)
views = stress.random_views(48, 128)
out = {}
classic = []
cl_ev = 0
for v in views:
    r.render(dataclasses.replace(v, method="classic")); f = r.read(); classic.append(f)
    cl_ev += f.de_evaluations["pass2"]
for k in (1.0, 0.9, 0.8, 0.75):
    a_p = c_p = hits_c = hits_a = ev = 0
    for v, c in zip(views, classic):
        r.render(dataclasses.replace(v, method="accel", params=dataclasses.replace(v.params, riding_factor=k)))
        a = r.read()
        x = stress.compare_methods(c, a, v); y = stress.compare_methods(a, c, v)
        a_p += x["tunnelled_pixels"]; hits_c += x["classic_hits"]; c_p += y["tunnelled_pixels"]; hits_a += y["classic_hits"]
        ev += a.de_evaluations["pass1"] + a.de_evaluations["pass2"]
    out[k] = dict(accel_passes=a_p / hits_c, classic_passes=c_p / hits_a, de_px=ev / (128*128*48), hits=hits_c)
    print(k, out[k], flush=True)
print("classic de/px", cl_ev / (128*128*48))
