"""The Pareto front as an inline SVG for map.html: one `<g id="gcs-cand-N">` per candidate.

Drawn by matplotlib (already a dependency) so the chart looks like pareto.png; the page wires a
click on a front point to drawing that candidate's route. Text stays text (`svg.fonttype none`)
and ids are salted with a constant, so the same candidates give the same SVG.
"""

from __future__ import annotations

import io

from gcs_planner.report.map_data import Pareto

FRONT, DOMINATED, PICK = "#1f6fb4", "#bbbbbb", "#e8590c"


def pareto_svg(pareto: Pareto) -> str:
    """The `<svg>` element (no XML prolog), axes in m and %."""
    import matplotlib
    from matplotlib.figure import Figure

    cands = pareto["candidates"]
    front = sorted((c for c in cands if not c["dominated"]), key=lambda c: c["path_length_m"])
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "gcs-map"}):
        fig = Figure(figsize=(4.2, 3.4), dpi=100)
        ax = fig.add_subplot()
        ax.plot(
            [c["path_length_m"] for c in front],
            [c["coverage_loss_pct"] for c in front],
            "-",
            color="#9ab",
            lw=1,
            zorder=1,
        )
        for c in cands:
            dominated = c["dominated"]
            ax.plot(
                [c["path_length_m"]],
                [c["coverage_loss_pct"]],
                "o",
                ms=4 if dominated else 6,
                color=DOMINATED if dominated else FRONT,
                mec="#888888" if dominated else "#0b3d66",
                gid=f"gcs-cand-{c['index']}",
                zorder=2 if dominated else 3,
            )
        chosen = next((c for c in cands if c["index"] == pareto["chosen"]), None)
        if chosen is not None:
            ax.annotate(
                f"{pareto['pick']} pick",
                (chosen["path_length_m"], chosen["coverage_loss_pct"]),
                xytext=(12, 12),
                textcoords="offset points",
                fontsize=8,
                color=PICK,
                arrowprops={"arrowstyle": "-", "color": PICK, "lw": 0.8},
            )
        ax.set_xlabel("path length, m")
        ax.set_ylabel("mean coverage loss, %")
        ax.set_title("Pareto front: click a blue point to draw its route", fontsize=9)
        ax.grid(True, lw=0.3)
        fig.tight_layout()
        buf = io.StringIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
    svg = buf.getvalue()
    return svg[svg.find("<svg") :]
