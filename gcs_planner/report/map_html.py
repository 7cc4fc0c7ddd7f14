"""map.html: one self-contained page (every script and style inside) drawn from one `MapData`.

The page is Leaflet (inlined from the installed package, see map_assets), our own glue
(`map_page.js` / `map_page.css`, package data) and the data as a JSON script element. Whether a
basemap can be shown is decided when the page is viewed, not when it is written: without one it
draws a plain background with a metre grid from the start, and says so.

Everything user-given (names) reaches the page only inside the JSON, with "</" escaped, and the
script puts it into the DOM as text; the template is filled in one pass, so a name that looks like
a placeholder stays a name.
"""

from __future__ import annotations

import html
import json
import re
from typing import Any

from gcs_planner.report.map_assets import leaflet, page_asset
from gcs_planner.report.map_data import MapData

DECIMALS = 7  # 1.1 cm of latitude: far below what a map shows, and half the file

LICENCE_NOTE = (
    "Contains Leaflet {version} (https://leafletjs.com, BSD-2-Clause: "
    "https://github.com/Leaflet/Leaflet/blob/main/LICENSE), read from the installed xstatic-leaflet "
    "package when this page was written. Basemap tiles, when online, are the providers' (attribution "
    "on the map)."
)

TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>%%TITLE%%</title>
<!-- %%NOTICE%% -->
<style>%%LEAFLET_CSS%%</style>
<style>%%PAGE_CSS%%</style>
</head>
<body class="%%BODY_CLASS%%" data-basemap-mode="checking">
<div id="gcs-wrap">
<div id="gcs-map"></div>
<aside id="gcs-side"><div id="gcs-chart">%%CHART%%</div><div id="gcs-cand-info"></div></aside>
</div>
<script id="gcs-data" type="application/json">%%DATA%%</script>
<script>%%LEAFLET_JS%%</script>
<script>%%PAGE_JS%%</script>
</body></html>
"""


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return round(value, DECIMALS)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_rounded(v) for v in value]
    return value


def data_json(data: MapData) -> str:
    """The data as the page embeds it: compact, rounded, never closing its script element."""
    text = json.dumps(_rounded(data), ensure_ascii=True, separators=(",", ":"), allow_nan=False)
    return text.replace("</", "<\\/")


def render_map_html(data: MapData) -> str:
    """The whole page as one string (UTF-8 text; write it with write_atomic)."""
    lib = leaflet()
    chart = ""
    if data["pareto"] is not None:
        from gcs_planner.report.pareto_chart import pareto_svg

        chart = pareto_svg(data["pareto"])
    parts = {
        "TITLE": html.escape(data["title"]),
        "NOTICE": LICENCE_NOTE.format(version=lib["version"]),
        "LEAFLET_CSS": lib["css"],
        "PAGE_CSS": page_asset("map_page.css"),
        "BODY_CLASS": "with-chart" if chart else "",
        "CHART": chart,
        "DATA": data_json(data),
        "LEAFLET_JS": lib["js"],
        "PAGE_JS": page_asset("map_page.js"),
    }
    return re.sub(r"%%([A-Z_]+)%%", lambda m: parts[m.group(1)], TEMPLATE)
