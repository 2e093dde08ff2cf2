"""docs/api.md is the rendering of the current OpenAPI document."""

from pathlib import Path

from app.api_doc import render


def test_api_reference_is_current():
    committed = (Path(__file__).resolve().parents[2] / "docs" / "api.md").read_text()
    assert committed == render(), "regenerate: python -m app.api_doc > docs/api.md"
