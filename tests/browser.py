"""What the Chromium tests share: Debian's browser, its start flags (no network of its own on
this closed machine) and where the screenshots go."""

from __future__ import annotations

import os

import pytest

from deployments import ROOT

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--no-first-run", "--disable-sync"]
ARTIFACTS = ROOT / "tests" / "artifacts"

needs_chromium = pytest.mark.skipif(not os.access(CHROMIUM, os.X_OK),
                                    reason=f"{CHROMIUM} is missing (apt-get install chromium; .ci/run does)")
