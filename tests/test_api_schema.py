"""Schemathesis against the live server's own OpenAPI document: every operation, examples
and generated requests (valid and invalid), bounded so it fits CI.  Checked: no 5xx, every
status, content type, header and body as documented, invalid requests refused, and the
bearer token enforced (the server runs with DUALROTOR_API_TOKENS set).

No operation is excluded.  One check is tuned, for the operations that take a scenario:
``positive_data_acceptance`` (schema-valid data must not get a 4xx) also allows 422 there,
because a JSON Schema cannot express what the scenario format checks beyond it: the
cross-field rules (inner radius below outer radius, discard below duration, nodes on the
shaft), the dotted ``overrides`` paths (any string matching the path pattern is schema-valid,
but only scenario keys exist), and the deployment's limits (DUALROTOR_MAX_*), which are
settings, not schema bounds.  The same holds for ``GET /compare``: the number of ids
(DUALROTOR_MAX_COMPARE_IDS) cannot be bounded in the schema of a comma-separated string.
The measurement upload (diagnosis routes) has such a rule too: exactly one of its two forms,
and a CSV text that parses.  :data:`REFUSED_BEYOND_SCHEMA` lists these operations with their
reasons.  Each such 422 still has to match its documented schema.  (The answer-size limits,
DUALROTOR_MAX_CHANNEL_POINTS and DUALROTOR_MAX_CAMPBELL_SPEEDS, are in the document itself.)

One phase runs once instead of five times: the coverage phase (the boundary and the
type-violating values of every field, enumerated) runs on ``POST /simulations`` only.  The
other four scenario operations (sweeps, studies, modes, campbell) embed the very same
Scenario schema component, whose enumeration costs ~1500 requests per operation (a minute
or more for the four on this shared machine); they still get the examples and the fuzzing
phases (valid and invalid requests), and test_api_validation checks their own fields'
bounds explicitly.
"""

from __future__ import annotations

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.config import SchemathesisConfig
from deployments import ApiServer, embedded_env

TOKEN = "schema-test-token-5f1c"
#: small synchronous analyses (the paper rotor has 34 shaft elements), so that the many valid
#: /modes and /campbell requests generated answer quickly on a shared 2-core machine
LIMITS = {"DUALROTOR_MAX_SWEEP_POINTS": "20", "DUALROTOR_MAX_STUDY_ITEMS": "20", "DUALROTOR_MAX_LINEAR_ELEMENTS": "36",
          "DUALROTOR_MAX_CAMPBELL_SPEEDS": "40", "DUALROTOR_MAX_CHANNEL_POINTS": "5000"}
SCENARIO_OPERATIONS = ("/api/v1/simulations", "/api/v1/sweeps", "/api/v1/studies", "/api/v1/modes",
                       "/api/v1/campbell")
#: operations whose valid-by-schema requests may still be refused with 422, and why
REFUSED_BEYOND_SCHEMA = {
    **{f"POST {path}": "scenario rules and limits beyond the JSON Schema (see above)" for path in SCENARIO_OPERATIONS},
    "GET /api/v1/compare": "DUALROTOR_MAX_COMPARE_IDS ids at most, in a comma-separated string",
    "POST /api/v1/measurements": "exactly one of 'csv' or 't' with 'channels', and the CSV text must parse",
}

ALLOW_422 = {"positive_data_acceptance": {"expected-statuses": ["2xx", "401", "404", "409", "422"]}}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("api-schema")), DUALROTOR_API_TOKENS=TOKEN,
                    **LIMITS).wait_ready()
    yield api
    api.stop_checked()


@pytest.fixture(scope="module")
def api_schema(server):
    config = SchemathesisConfig.from_dict({
        "seed": 20250107,
        "headers": {"Authorization": f"Bearer {TOKEN}"},
        "request-timeout": 30,
        "generation": {"max-examples": 25},
        # (filters of one entry are alternatives: operations are named exactly)
        "operations": [
            {"include-name": list(REFUSED_BEYOND_SCHEMA), "checks": ALLOW_422},
            {"include-name": [f"POST {path}" for path in SCENARIO_OPERATIONS[1:]],
             "phases": {"coverage": {"enabled": False}}}],
    })
    return schemathesis.openapi.from_url(f"{server.url}/openapi.json", config=config)


schema = schemathesis.pytest.from_fixture("api_schema")


@schema.parametrize()
@settings(deadline=None, suppress_health_check=list(HealthCheck))
def test_api_conforms_to_its_schema(case):
    case.call_and_validate()
