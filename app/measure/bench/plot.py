"""The sweep's plot: cost against error, one curve per method (matplotlib, optional)."""

from __future__ import annotations

from pathlib import Path

from app.measure.bench.sweep import defaults_verdict, mark_pareto
from app.errors import UserError
from app.output.atomic import atomic_path


def pyplot():
    """matplotlib.pyplot (Agg backend), or a UserError saying how to get it or do without."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise UserError("the sweep plot needs matplotlib (pip install matplotlib, or pip install -e '.[bench]'); "
                          "pass --no-plot to skip it") from None
    return plt


def write_plot(points: list[dict], path: Path, *, cost: str, error: str, title: str) -> Path:
    """Time (or DE evaluations) against error, one curve per method (its own Pareto front), every
    setting as a dot, the overall front circled, the shipped defaults starred."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=120)
    d = defaults_verdict(points)["defaults"]
    for label in dict.fromkeys(p["method"] for p in points):
        pts = [p for p in points if p["method"] == label and p["cost"] is not None and p["error"] is not None]
        if not pts:
            continue
        mark_pareto(pts, "method_front")
        line = ax.plot([p["cost"] for p in pts], [p["error_display"] for p in pts], "o", alpha=0.35, ms=4)[0]
        front = sorted((p for p in pts if p["method_front"]), key=lambda p: p["cost"])
        ax.plot([p["cost"] for p in front], [p["error_display"] for p in front], "-", color=line.get_color(),
                label=label)
    front = [p for p in points if p.get("pareto")]
    ax.plot([p["cost"] for p in front], [p["error_display"] for p in front], "o", mfc="none", mec="black", ms=9,
            label="Pareto front (all methods)")
    shipped = [p for p in points if all(p[k] == d[k] for k in d) and p["cost"] is not None]
    if shipped:
        ax.plot([shipped[0]["cost"]], [shipped[0]["error_display"]], "*", color="black", ms=14, label="shipped defaults")
    wall = any(p.get("ms_source") != "gpu" for p in points)
    ax.set_xlabel(("wall time per frame, ms (mean over scenes; the GPU timer was not trusted)" if wall
                   else "GPU time per frame, ms (mean over scenes; timer queries)") if cost == "time"
                  else "DE evaluations per pixel (mean over scenes)")
    ax.set_ylabel(f"{error} against the reference (mean over scenes)")
    ax.set_xscale("log")
    if error != "psnr" and all(p["error_display"] and p["error_display"] > 0 for p in points if p["error"] is not None):
        ax.set_yscale("log")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp)
    except OSError as e:
        raise UserError(f"cannot write the plot {str(path)!r}: {e.strerror or e}") from None
    finally:
        plt.close(fig)
    return path
