"""What map.html carries besides our own data: Leaflet, read from the installed package, and the
basemap list.

Nothing third-party is kept in this repository. Leaflet's JS and CSS come from the `xstatic-leaflet`
wheel on PyPI at run time (found through its distribution record, so no import and no namespace
hook is needed), with the images its CSS refers to inlined as data: URIs so the page works from a
USB stick. Tile URLs and attributions come from `xyzservices`; they are only addresses, fetched by
the viewer's browser when it has a network.
"""

from __future__ import annotations

import base64
import importlib.metadata
import importlib.resources
import re
from functools import cache
from pathlib import Path
from typing import TypedDict

from gcs_planner.errors import GcsError

LEAFLET_DIST = "XStatic-Leaflet"
LEAFLET_DATA = "xstatic/pkg/leaflet/data"  # the XStatic standard's BASE_DIR inside the wheel
INSTALL_HINT = "pip install 'xstatic-leaflet>=1.9.3,<2'"


class MapAssetError(GcsError):
    """Leaflet is not installed (or not in the expected layout): no map can be written."""


class Leaflet(TypedDict):
    js: str
    css: str  # images inlined
    version: str


class Basemap(TypedDict):
    name: str
    url: str
    attribution: str  # HTML, as the provider asks for it
    max_native_zoom: int
    needs_referrer: bool  # the server refuses requests without a Referer: a page from file:// has none


# (label, xyzservices provider, needs a Referer). tile.openstreetmap.org blocks requests without a
# Referer and a page opened from file:// never sends one, so the page offers it only when served
# over http(s); from a file the street layer is Esri's. Both Esri layers are used under Esri's
# terms of use (attribution shown on the map); whether they cover a given commercial use is the
# operator's call (README, "Map").
BASEMAPS = (
    ("OpenStreetMap", "OpenStreetMap.Mapnik", True),
    ("Streets (Esri World Street Map)", "Esri.WorldStreetMap", False),
    ("Satellite (Esri World Imagery)", "Esri.WorldImagery", False),
)


def _leaflet_dir() -> Path:
    try:
        dist = importlib.metadata.distribution(LEAFLET_DIST)
    except importlib.metadata.PackageNotFoundError:
        raise MapAssetError(f"map.html needs Leaflet, which is not installed: {INSTALL_HINT}") from None
    base = Path(str(dist.locate_file(LEAFLET_DATA)))
    if not (base / "leaflet.js").is_file() or not (base / "leaflet.css").is_file():
        raise MapAssetError(f"{LEAFLET_DIST} has no {LEAFLET_DATA}/leaflet.js: reinstall it ({INSTALL_HINT})")
    return base


@cache
def leaflet() -> Leaflet:
    """Leaflet's JS and CSS, CSS images as data: URIs; refused if either would close its tag."""
    base = _leaflet_dir()
    js = (base / "leaflet.js").read_text(encoding="utf-8")
    css = (base / "leaflet.css").read_text(encoding="utf-8")

    def inline(m: re.Match[str]) -> str:
        image = base / m.group(1)
        if not image.is_file():
            raise MapAssetError(f"{LEAFLET_DIST} lacks {m.group(1)}: reinstall it ({INSTALL_HINT})")
        return "url(data:image/png;base64," + base64.b64encode(image.read_bytes()).decode("ascii") + ")"

    css = re.sub(r"url\((images/[^)]+\.png)\)", inline, css)
    for name, text, tag in (("leaflet.js", js, "</script"), ("leaflet.css", css, "</style")):
        if tag in text.lower():
            raise MapAssetError(f"{name} contains {tag}>: it cannot be inlined safely")
    found = re.search(r"Leaflet (\d+\.\d+\.\d+)", js)
    return Leaflet(js=js, css=css, version=found.group(1) if found else "unknown")


@cache
def basemaps() -> tuple[Basemap, ...]:
    """The layers the page offers when it has a network, in order of preference."""
    import xyzservices.providers as xyz

    out = []
    for label, name, needs_referrer in BASEMAPS:
        provider = xyz.query_name(name)
        out.append(
            Basemap(
                name=label,
                url=provider.build_url(),
                attribution=provider.html_attribution,
                max_native_zoom=int(provider.get("max_zoom") or 19),
                needs_referrer=needs_referrer,
            )
        )
    return tuple(out)


def page_asset(name: str) -> str:
    """Our own script or style for the page (package data beside this module)."""
    return importlib.resources.files(__package__ or "gcs_planner.report").joinpath(name).read_text("utf-8")
