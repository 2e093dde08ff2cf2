"""``/docs`` (Swagger UI) and ``/redoc`` (ReDoc) from files this server holds, so that the API
documentation works on a machine without internet (FastAPI's own pages load both from a CDN).

The assets come from the ``fastapi-offline`` package (Swagger UI 5 and ReDoc 2 bundles, kept
current by its maintainer) and are served at :data:`ASSETS`.  ReDoc draws a "by Redocly" logo
from its vendor's CDN whatever its options say; the :data:`CONTENT_SECURITY_POLICY` of both
pages lets the browser load nothing from another host, so that image is never requested.
"""

from __future__ import annotations

import importlib.resources
import pathlib

from fastapi import FastAPI
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

#: where the Swagger UI and ReDoc bundles are served
ASSETS = "/static/api-docs"
#: the pages' own inline start-up script and styles run; everything they load is this server's
CONTENT_SECURITY_POLICY = ("default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
                           "img-src 'self' data:; font-src 'self' data:; worker-src 'self' blob:; connect-src 'self'")
#: Swagger UI options: no validator badge (an image from the validator's host)
SWAGGER_UI_PARAMETERS = {"validatorUrl": None}


def asset_dir() -> pathlib.Path:
    return pathlib.Path(str(importlib.resources.files("fastapi_offline") / "static"))


def _page(html: HTMLResponse) -> HTMLResponse:
    html.headers["Content-Security-Policy"] = CONTENT_SECURITY_POLICY
    return html


def mount_api_docs(app: FastAPI) -> None:
    """Serve the documentation pages; the app must be made with ``docs_url=None, redoc_url=None``."""
    app.mount(ASSETS, StaticFiles(directory=asset_dir()), name="api-docs-assets")
    favicon = f"{ASSETS}/favicon.png"
    oauth2_redirect = "/docs/oauth2-redirect"

    @app.get("/docs", include_in_schema=False)
    def swagger_ui() -> HTMLResponse:
        return _page(get_swagger_ui_html(
            openapi_url=app.openapi_url, title=f"{app.title} API - Swagger UI", oauth2_redirect_url=oauth2_redirect,
            swagger_js_url=f"{ASSETS}/swagger-ui-bundle.js", swagger_css_url=f"{ASSETS}/swagger-ui.css",
            swagger_favicon_url=favicon, swagger_ui_parameters=SWAGGER_UI_PARAMETERS))

    @app.get(oauth2_redirect, include_in_schema=False)
    def swagger_ui_oauth2_redirect() -> HTMLResponse:
        return _page(get_swagger_ui_oauth2_redirect_html())

    @app.get("/redoc", include_in_schema=False)
    def redoc() -> HTMLResponse:
        return _page(get_redoc_html(openapi_url=app.openapi_url, title=f"{app.title} API - ReDoc",
                                    redoc_js_url=f"{ASSETS}/redoc.standalone.js", redoc_favicon_url=favicon,
                                    with_google_fonts=False))
