"""Nothing the server sends makes a browser reach another host: the dashboard, ``/docs`` and
``/redoc`` work on a machine without internet.

Starting from every HTML page, the test follows what each page loads (``src``/``href``, CSS
``url()`` and ``@import``, the dashboard's ES-module imports) and fetches it from the app.
Our own pages, styles and scripts name no outside URL at all.  The third-party bundles
(plotly.js, Swagger UI, ReDoc) carry URLs in their code as identifiers, messages and links
for the reader; each host they name is listed in :data:`BUNDLE_HOSTS` with why it is never
fetched here, so that an upgrade bringing a new one fails this test until someone looks.
``tests/test_frontend/test_dashboard.py`` loads the pages in Chromium with outside requests blocked.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser
from urllib.parse import urljoin, urlsplit

import pytest
from fastapi.testclient import TestClient

from app.docs_pages import ASSETS
from app.main import create_app

PAGES = ["/", "/docs", "/redoc", "/docs/oauth2-redirect"]
URL = re.compile(r"""(?:https?:)?//([a-z0-9-]+(?:\.[a-z0-9-]+)*)""", re.IGNORECASE)
ABSOLUTE = re.compile(r"https?://([a-z0-9-]+(?:\.[a-z0-9-]+)*)", re.IGNORECASE)
CSS_REFERENCE = re.compile(r"""url\(\s*['"]?([^'")]+)|@import\s+['"]([^'"]+)""")
JS_IMPORT = re.compile(r"""(?:\bfrom\s*|\bimport\s*\(?\s*)['"]([^'"]+)['"]""")

_IDENTIFIERS = "namespace or schema identifier, compared as text"
_READER_LINK = "a link or a message for the reader, never fetched by the page"
_UNUSED = "a feature these pages do not use"
#: outside hosts named inside third-party bundles, and why the page never fetches them
BUNDLE_HOSTS = {
    "/static/plotly.min.js": {
        "www.w3.org": _IDENTIFIERS, "github.com": _READER_LINK, "feross.org": _READER_LINK,
        "plotly.com": _READER_LINK, "get.webgl.org": _READER_LINK, "maplibre.org": _READER_LINK,
        "www.esri.com": _READER_LINK, "www.openstreetmap.org": _READER_LINK, "wiki.openstreetmap.org": _READER_LINK,
        "syntheti.cc": _READER_LINK, "getify.mit-license.org": _READER_LINK,
        # map tiles, map fonts and icons, geo outlines, the chart-studio server: map and geo traces only
        "geoserveis.icgc.cat": _UNUSED, "tilemaps.icgc.cat": _UNUSED, "fonts.openmaptiles.org": _UNUSED,
        "basemaps.cartocdn.com": _UNUSED, "tiles.basemaps.cartocdn.com": _UNUSED,
        "server.arcgisonline.com": _UNUSED, "tile.openstreetmap.org": _UNUSED, "cdn.jsdelivr.net": _UNUSED,
        "cdn.plot.ly": _UNUSED, "cloud.plotly.com": _UNUSED,
    },
    f"{ASSETS}/swagger-ui-bundle.js": {
        "www.w3.org": _IDENTIFIERS, "json-schema.org": _IDENTIFIERS, "spec.openapis.org": _IDENTIFIERS,
        "spdx.org": _IDENTIFIERS, "datatracker.ietf.org": _READER_LINK, "www.rfc-editor.org": _READER_LINK,
        "github.com": _READER_LINK, "swagger.io": _READER_LINK, "reactjs.org": _READER_LINK,
        "redux.js.org": _READER_LINK, "fb.me": _READER_LINK,
        # a link-detection library's profile URLs for @mentions and #tags in descriptions
        "twitter.com": _READER_LINK, "instagram.com": _READER_LINK, "www.tiktok.com": _READER_LINK,
        "www.facebook.com": _READER_LINK, "soundcloud.com": _READER_LINK,
        # dummy bases for URL parsing, and examples in messages
        "base": _IDENTIFIERS, "vladimirgorej.com": _IDENTIFIERS, "example.com": _IDENTIFIERS,
        "validator.swagger.io": "the validator badge, off (validatorUrl null in app.docs_pages)",
    },
    f"{ASSETS}/redoc.standalone.js": {
        "www.w3.org": _IDENTIFIERS, "json-schema.org": _IDENTIFIERS, "raw.githubusercontent.com": _IDENTIFIERS,
        "example.com": _IDENTIFIERS, "api": _IDENTIFIERS,
        "github.com": _READER_LINK, "redocly.com": _READER_LINK, "stackoverflow.com": _READER_LINK,
        "reactjs.org": _READER_LINK, "marked.js.org": _READER_LINK, "git.io": _READER_LINK, "fb.me": _READER_LINK,
        "cdn.redoc.ly": "the 'by Redocly' logo: refused by the page's Content-Security-Policy (img-src 'self')",
    },
    f"{ASSETS}/swagger-ui.css": {"www.w3.org": _IDENTIFIERS},
}


class _References(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.urls: list[str] = []
        self.inline: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.urls.extend(value for name, value in attrs if name in ("src", "href", "action", "poster") and value)
        self.urls.extend(m.group(1) or m.group(2) for _, value in attrs if value
                         for m in CSS_REFERENCE.finditer(value))

    def handle_data(self, data: str) -> None:
        self.inline.append(data)


def _references(path: str, content_type: str, text: str) -> tuple[list[str], str]:
    """(what a document at ``path`` loads, its text that could name outside URLs)."""
    if "html" in content_type:
        parser = _References()
        parser.feed(text)
        return parser.urls, "\n".join(parser.inline + parser.urls)
    if "css" in content_type:
        return [m.group(1) or m.group(2) for m in CSS_REFERENCE.finditer(text)], text
    if "javascript" in content_type and path not in BUNDLE_HOSTS:
        return JS_IMPORT.findall(text), text
    return [], text


@pytest.fixture(scope="module")
def served():
    """{path: (content type, text)} of every page and every asset they load, crawled from the app."""
    client = TestClient(create_app())
    seen: dict[str, tuple[str, str]] = {}
    queue = [(page, page) for page in PAGES]
    while queue:
        path, referrer = queue.pop()
        if path in seen:
            continue
        r = client.get(path)
        assert r.status_code == 200, f"{path} (loaded by {referrer}): {r.status_code}"
        content_type = r.headers["content-type"]
        text = r.text if content_type.startswith(("text/", "application/javascript", "application/json")) else ""
        seen[path] = (content_type, text)
        for ref in _references(path, content_type, text)[0]:
            if ref.startswith(("#", "data:", "blob:", "mailto:")):
                continue
            target = urlsplit(urljoin(f"http://testserver{path}", ref))
            assert target.netloc == "testserver", f"{path} loads {ref} from another host"
            queue.append((target.path, path))
    return seen


def test_every_page_and_asset_is_served_from_the_app(served):
    assert {"/", "/docs", "/redoc", "/static/plotly.min.js", "/js/main.js", "/js/views/compare.js",
            f"{ASSETS}/swagger-ui-bundle.js", f"{ASSETS}/swagger-ui.css", f"{ASSETS}/redoc.standalone.js"} <= set(served)


def test_our_pages_styles_and_scripts_name_no_outside_host(served):
    for path, (content_type, text) in served.items():
        if path in BUNDLE_HOSTS:
            continue
        scanned = _references(path, content_type, text)[1]
        hosts = sorted({m.group(1) for m in (URL if "html" in content_type else ABSOLUTE).finditer(scanned)})
        assert not hosts, f"{path} names {hosts}"


@pytest.mark.parametrize("bundle", sorted(BUNDLE_HOSTS))
def test_third_party_bundles_name_only_hosts_they_never_fetch(served, bundle):
    named = {m.group(1).lower() for m in ABSOLUTE.finditer(served[bundle][1])}
    unexplained = named - set(BUNDLE_HOSTS[bundle])
    assert not unexplained, f"{bundle} names hosts not reviewed yet: {sorted(unexplained)}"


def test_docs_pages_forbid_loading_from_other_hosts():
    client = TestClient(create_app())
    for page in ("/docs", "/redoc"):
        policy = client.get(page).headers["content-security-policy"]
        directives = dict(d.strip().split(" ", 1) for d in policy.split(";"))
        assert directives["default-src"] == "'self'"
        assert all(source in ("'self'", "'none'", "'unsafe-inline'", "data:", "blob:") for d in directives.values()
                   for source in d.split()), policy
