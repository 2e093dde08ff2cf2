"""Bearer tokens: when ``DUALROTOR_API_TOKENS`` is set, every ``/api`` route but the health
check needs ``Authorization: Bearer <token>`` (the health check then tells others its status
only); each configured token is compared in constant
time (``hmac.compare_digest``), all of them, so the answer's timing tells nothing."""

from __future__ import annotations

import hmac
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from .errors import ApiError

bearer = HTTPBearer(auto_error=False, scheme_name="bearer",
                    description="A token of DUALROTOR_API_TOKENS; only enforced when that setting is set.")

UNAUTHORIZED = {"WWW-Authenticate": 'Bearer realm="dualrotor"'}


def token_valid(presented: str, tokens: list[str]) -> bool:
    given = presented.encode()
    valid = False
    for token in tokens:
        valid |= hmac.compare_digest(given, token.encode())
    return valid


def may_see_details(request: Request) -> bool:
    """Whether the request may read the deployment's details: no tokens are set, or it
    carries a valid one (the open health route answers others with its status only)."""
    tokens = request.app.state.settings.tokens
    scheme, _, presented = request.headers.get("authorization", "").partition(" ")
    return not tokens or (scheme.lower() == "bearer" and token_valid(presented.strip(), tokens))


def require_token(request: Request,
                  credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> None:
    tokens = request.app.state.settings.tokens
    if not tokens:
        return
    if credentials is None:
        raise ApiError(401, "this server needs 'Authorization: Bearer <token>'", headers=UNAUTHORIZED)
    if not token_valid(credentials.credentials, tokens):
        raise ApiError(401, "invalid bearer token",
                       headers={"WWW-Authenticate": 'Bearer realm="dualrotor", error="invalid_token"'})
