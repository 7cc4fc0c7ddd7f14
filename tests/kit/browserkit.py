"""Headless Debian Chromium (through Playwright, no browser download) for the map tests.

`collect` opens map.html pages from file:// and records what a person would see: the basemap mode
and its note, element counts, what hover and click show, a Pareto click, console errors and a
screenshot's statistics. As root it runs in a new, empty network namespace (`unshare --net`: not
even loopback), so "the network is off" is a fact of the machine, not a browser setting:

    unshare --net python tests/kit/browserkit.py SPEC.json FACTS.json
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

CHROMIUM = os.environ.get("GCS_CHROMIUM", "/usr/bin/chromium")
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # whatever escapes interception resolves nowhere (loopback stays: the served-over-http test)
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
]
VIEWPORT = {"width": 1400, "height": 900}
NOT_FILE = re.compile(r"^(?!file:).*")

COUNT_JS = """() => {
  const n = s => document.querySelectorAll(s).length;
  const routes = [...document.querySelectorAll('path.gcs-route')];
  return {route: routes.length, obstacle: n('path.gcs-obstacle'), margin: n('path.gcs-margin'),
    fence: n('path.gcs-fence'), fence_inclusion: n('path.gcs-fence-inclusion'),
    boundary: n('path.gcs-boundary'),
    checkpoint: n('path.gcs-checkpoint'), label: n('.leaflet-tooltip.gcs-cp-label'),
    relocated: n('path.gcs-checkpoint.gcs-relocated'), search_circle: n('path.gcs-search-circle'),
    reloc_arrow: n('path.gcs-reloc-arrow'), original: n('.gcs-original'), track: n('path.gcs-track'),
    reached: n('path.gcs-checkpoint.gcs-reached'), missed: n('path.gcs-checkpoint.gcs-missed'),
    missed_names: [...document.querySelectorAll('path.gcs-checkpoint.gcs-missed')]
      .map(e => e.getAttribute('data-name')),
    unverified: n('path.gcs-checkpoint.gcs-unverified'), injected_img: n('#gcs-map img:not(.leaflet-tile)'),
    groups: [...new Set(routes.map(e => e.getAttribute('data-group')))],
    route_strokes: routes.map(e => [e.getAttribute('data-group'), e.getAttribute('stroke')]),
    track_strokes: [...document.querySelectorAll('path.gcs-track')]
      .map(e => [e.getAttribute('data-group'), e.getAttribute('stroke')]),
    plan: document.body.dataset.plan || null, candidate: document.body.dataset.candidate || null,
    route_d: routes.map(e => e.getAttribute('d')),
    labels: [...document.querySelectorAll('.leaflet-tooltip.gcs-cp-label')].map(e => e.textContent),
    tiles: n('img.leaflet-tile'), tiles_loaded: n('img.leaflet-tile-loaded'), grid: n('canvas.gcs-grid'),
    mode: document.body.dataset.basemapMode,
    mode_text: (document.getElementById('gcs-mode') || {}).textContent || '',
    layers: [...document.querySelectorAll('.leaflet-control-layers-base label')]
      .map(e => e.textContent.trim()),
    online: navigator.onLine};
}"""


LABELS_SETTLED = """document.querySelectorAll('.leaflet-tooltip.gcs-cp-label').length
  === document.querySelectorAll('path.gcs-checkpoint').length"""


def unavailable() -> str | None:
    """Why no browser test can run here, or None."""
    if not Path(CHROMIUM).exists():
        return f"no Chromium at {CHROMIUM} (.ci/run installs Debian's chromium when it runs as root)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install -e '.[test]')"
    return None


def netns_unavailable() -> str | None:
    """Why the pages cannot be opened in an empty network namespace, or None."""
    unshare = shutil.which("unshare")
    if unshare is None:
        return "no unshare (util-linux) to cut the network off"
    if os.geteuid() != 0:
        return "not root: unshare --net needs root"
    probe = subprocess.run([unshare, "--net", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        return f"unshare --net refused here: {probe.stderr.strip()[:120]}"
    return None


def image_stats(png: bytes) -> dict[str, float]:
    import numpy as np
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    codes = (rgb[..., 0] << 16 | rgb[..., 1] << 8 | rgb[..., 2]).ravel()
    _, counts = np.unique(codes, return_counts=True)
    return {
        "std": round(float(rgb.mean(axis=2).std()), 2),
        "colours": len(counts),
        "top_colour_share": round(float(counts.max() / codes.size), 3),
    }


def png(rgb: tuple[int, int, int]) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (256, 256), rgb).save(buf, "PNG")
    return buf.getvalue()


def launch(pw: Any) -> Any:
    return pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)


def open_page(browser: Any, url: str, route: Any = None) -> tuple[Any, Any, dict[str, Any]]:
    """A fresh context and page at `url`, logging errors; `route(ctx)` installs interception."""
    ctx = browser.new_context(viewport=VIEWPORT)
    if route is not None:
        route(ctx)
    page = ctx.new_page()
    log: dict[str, Any] = {"errors": [], "failed_requests": [], "requests": []}

    def console(msg: Any) -> None:
        if msg.type != "error":
            return
        where = (msg.location or {}).get("url", "")
        if msg.text.startswith("Failed to load resource") and not where.startswith("file:"):
            log["failed_requests"].append(where[:120])  # a tile the network did not deliver
        else:
            log["errors"].append(f"{msg.text} @ {where[:120]}")

    page.on("console", console)
    page.on("pageerror", lambda exc: log["errors"].append(f"pageerror: {exc}"))
    page.on("request", lambda req: log["requests"].append(req.url[:120]))
    page.goto(url)
    page.wait_for_function("document.body.dataset.ready === '1'", timeout=20000)
    page.wait_for_function("document.body.dataset.basemapMode !== 'checking'", timeout=30000)
    return ctx, page, log


def _pareto_click(page: Any, candidate: int, dominated: int | None) -> dict[str, Any]:
    """A real mouse click where the candidate is drawn (if it is on top there), then a dominated one."""
    where = page.evaluate(
        """id => { const g = document.getElementById(id); const r = g.getBoundingClientRect();
        const x = r.left + r.width / 2, y = r.top + r.height / 2; const e = document.elementFromPoint(x, y);
        const h = e && e.closest('g[id^="gcs-cand-"]'); return {x, y, hit: h ? h.id : null}; }""",
        f"gcs-cand-{candidate}",
    )
    out: dict[str, Any] = {"before": page.evaluate(COUNT_JS), "hit": where["hit"]}
    if where["hit"] == f"gcs-cand-{candidate}":
        page.mouse.click(where["x"], where["y"])
    else:  # another candidate covers it: choose it from the list instead
        page.select_option("#gcs-cand-select", str(candidate))
    page.wait_for_function(f"document.body.dataset.candidate === '{candidate}'", timeout=5000)
    page.wait_for_function(LABELS_SETTLED, timeout=5000)  # the old labels fade out
    out["after"] = page.evaluate(COUNT_JS)
    out["selected"] = page.eval_on_selector_all("#gcs-chart g.gcs-selected", "e => e.map(g => g.id)")
    out["cand_info"] = page.inner_text("#gcs-cand-info")
    if dominated is not None:
        page.dispatch_event(f"#gcs-chart g#gcs-cand-{dominated}", "click")
        page.wait_for_timeout(200)
        out["after_dominated"] = page.evaluate(COUNT_JS)
    return out


def collect_page(browser: Any, spec: dict[str, Any], route: Any = None) -> dict[str, Any]:
    """Everything one page shows; spec: path, shot, hover (checkpoint indices), candidate, dominated."""
    ctx, page, log = open_page(browser, Path(spec["path"]).resolve().as_uri(), route)
    try:
        facts: dict[str, Any] = {"counts": page.evaluate(COUNT_JS)}
        facts["scale_visible"] = page.is_visible(".leaflet-control-scale-line")
        facts["scale_text"] = page.inner_text(".leaflet-control-scale-line")
        facts["mode_visible"] = page.is_visible("#gcs-mode")
        facts["hover"], facts["popup"] = {}, {}
        for cp in spec.get("hover", []):
            sel = f'path.gcs-checkpoint[data-cp="{cp}"]'
            page.hover(sel)
            facts["hover"][str(cp)] = page.inner_text("#gcs-info")
            page.click(sel)
            page.wait_for_selector(".leaflet-popup-content", timeout=3000)
            facts["popup"][str(cp)] = page.inner_text(".leaflet-popup-content")
            page.evaluate("window.gcsMap.map.closePopup()")
        if spec.get("candidate") is not None:
            facts["pareto"] = _pareto_click(page, spec["candidate"], spec.get("dominated"))
        page.mouse.move(5, 5)
        page.wait_for_timeout(300)
        shot = page.screenshot(path=spec.get("shot"))
        facts["screenshot"] = image_stats(shot)
        facts.update(log)
        return facts
    finally:
        ctx.close()


def collect(specs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = launch(pw)
        try:
            return [collect_page(browser, s) for s in specs]
        finally:
            browser.close()


def collect_offline(specs: list[dict[str, Any]], work: Path) -> list[dict[str, Any]]:
    """`collect` in an empty network namespace (root); the caller checked netns_unavailable()."""
    spec_file, facts_file = work / "spec.json", work / "facts.json"
    spec_file.write_text(json.dumps(specs))
    cmd = ["unshare", "--net", sys.executable, __file__, str(spec_file), str(facts_file)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if run.returncode != 0:
        raise RuntimeError(f"offline collection failed ({run.returncode}):\n{run.stderr[-3000:]}")
    return json.loads(facts_file.read_text())


if __name__ == "__main__":
    facts = collect(json.loads(Path(sys.argv[1]).read_text()))
    Path(sys.argv[2]).write_text(json.dumps(facts, indent=1))
