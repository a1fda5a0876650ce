"""The page's token and Origin checks, as a plain ASGI middleware in front of every route.

The page can change code that tf_node runs, so (as Jupyter does) every request carries a secret token: in
``?token=``, an ``Authorization: token ...`` header, or the cookie the first ``?token=`` visit sets. A
websocket must carry it too, and its Origin must be this server's own (a page on another site cannot open
a socket to 127.0.0.1 with the user's cookie). Requests that change something must not come from another
Origin either; the cookie is SameSite=Strict besides.
"""
from __future__ import annotations

import hmac
import secrets
from http.cookies import SimpleCookie
from typing import Iterable, List, Optional
from urllib.parse import parse_qs

COOKIE = "tf_node_web_token"
UNSAFE_METHODS = {"POST", "PUT", "PATCH", "DELETE"}


def new_token() -> str:
    return secrets.token_urlsafe(24)


def own_origins(host: str, port: int, extra: Iterable[str] = ()) -> List[str]:
    """The Origins a browser sends for pages of this server."""
    hosts = {host, "127.0.0.1", "localhost"} if host in ("127.0.0.1", "localhost", "0.0.0.0", "::") else {host}
    return sorted({f"http://{h}:{port}" for h in hosts} | set(extra))


def _header(scope, name: bytes) -> Optional[str]:
    for key, value in scope.get("headers", []):
        if key == name:
            return value.decode("latin-1")
    return None


def token_of(scope) -> Optional[str]:
    """The token a request carries (query, Authorization header or cookie), or None."""
    query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
    if query.get("token"):
        return query["token"][0]
    authorization = _header(scope, b"authorization")
    if authorization and authorization.lower().startswith("token "):
        return authorization[6:].strip()
    cookie = _header(scope, b"cookie")
    if cookie:
        jar = SimpleCookie()
        try:
            jar.load(cookie)
        except Exception:  # noqa: BLE001 - a malformed cookie header is no token
            return None
        if COOKIE in jar:
            return jar[COOKIE].value
    return None


class TokenMiddleware:
    def __init__(self, app, token: str, origins: Iterable[str]):
        if not token:
            raise ValueError("the web page needs a token")
        self.app, self.token, self.origins = app, token, set(origins)

    def _valid(self, scope) -> bool:
        given = token_of(scope)
        return given is not None and hmac.compare_digest(given.encode(), self.token.encode())

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        origin = _header(scope, b"origin")
        if scope["type"] == "websocket":
            if not self._valid(scope) or origin not in self.origins:
                await receive()  # the websocket.connect message
                # Closed before the handshake completes: the server answers HTTP 403 and no socket opens.
                await send({"type": "websocket.close", "code": 1008})
                return
            return await self.app(scope, receive, send)
        if not self._valid(scope):
            return await _plain(send, 401, "401: token required: open the URL with ?token=... that the "
                                           "web node printed in its log")
        if scope["method"] in UNSAFE_METHODS and origin is not None and origin not in self.origins:
            return await _plain(send, 403, f"403: requests from Origin {origin} are refused")
        return await self.app(scope, receive, send)


async def _plain(send, status: int, text: str) -> None:
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"text/plain; charset=utf-8")]})
    await send({"type": "http.response.body", "body": text.encode()})
