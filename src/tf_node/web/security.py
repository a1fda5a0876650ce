"""The page's checks, as a plain ASGI middleware in front of every route: Host, token, Origin, headers.

The page can change code that tf_node runs, so (as Jupyter does) every request carries a secret token: in
``?token=`` or an ``Authorization: token ...`` header. The page's own script keeps the token in the tab's
``sessionStorage``, which a browser keeps apart per origin (scheme, host *and port*), and sends it with each
API call and on the websocket.

The cookie the token URL sets is not the token and opens nothing but the page's shell (``/`` and
``/static/``: the repository's HTML and scripts), so that a reload works. Browsers do not isolate cookies by
port: every other web server on 127.0.0.1 receives this cookie, whatever its name or flags, so it must not be
worth anything. Its name carries the port, as Jupyter's does, so that two pages in one browser keep their
own; it is ``HttpOnly``, ``SameSite=Strict``, ``Path=/``, and on https ``Secure`` with the ``__Host-`` prefix.

A ``Host`` that is not this server's (a DNS-rebinding page) is refused. A websocket's Origin must be this
server's own (a page on another site cannot open a socket to 127.0.0.1), and requests that change something
must not come from another Origin either. Every answer forbids framing and MIME sniffing.
"""
from __future__ import annotations

import hashlib
import hmac
import secrets
from typing import Iterable, List, Optional, Set
from urllib.parse import parse_qs, urlsplit

from starlette.requests import cookie_parser

UNSAFE_METHODS = {"POST", "PUT", "PATCH", "DELETE"}
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")
WILDCARD_HOSTS = ("0.0.0.0", "::", "")
SECURITY_HEADERS = [
    (b"x-frame-options", b"DENY"),
    (b"content-security-policy", b"frame-ancestors 'none'"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
]
"""On every HTTP answer: no other page may frame this one (clickjacking), no script or style is sniffed from
a body of another type, and no URL of the page (the token URL included) goes out as a Referer."""


def new_token() -> str:
    return secrets.token_urlsafe(24)


def cookie_name(port: int, secure: bool = False) -> str:
    """The shell cookie's name: one per port (Jupyter's ``username-host-port``), so two pages in one browser
    do not overwrite each other's; ``__Host-`` (which needs ``Secure``) where the page is served over https."""
    return f"{'__Host-' if secure else ''}tf_node_web_{port}"


def cookie_value(token: str, port: int) -> str:
    """What the shell cookie holds: derived from the token (HMAC-SHA256), never the token itself."""
    return hmac.new(token.encode(), f"tf_node_web shell cookie {port}".encode(), hashlib.sha256).hexdigest()


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def own_origins(host: str, port: int, extra: Iterable[str] = ()) -> List[str]:
    """The Origins a browser sends for pages of this server."""
    return sorted({f"http://{h}:{port}" for h in _own_host_names(host)} | set(extra))


def _own_host_names(host: str) -> Set[str]:
    names = {_url_host(h) for h in LOOPBACK_HOSTS}
    if host not in WILDCARD_HOSTS:
        names.add(_url_host(host.lower()))
    return names


def allowed_hosts(host: str, port: int, origins: Iterable[str] = (), extra: Iterable[str] = ()) -> Set[str]:
    """The ``Host`` headers this server answers: 127.0.0.1, localhost and [::1] at its port, the bound host
    (unless a wildcard), the hosts of ``allowed_origins`` (an ssh tunnel's local port) and ``allowed_hosts``."""
    hosts = {f"{name}:{port}" for name in _own_host_names(host)}
    if port == 80:
        hosts |= _own_host_names(host)
    for origin in origins:
        netloc = urlsplit(origin).netloc.lower()
        if netloc:
            hosts.add(netloc)
    hosts |= {h.lower() for h in extra}
    return hosts


def _header(scope, name: bytes) -> Optional[str]:
    for key, value in scope.get("headers", []):
        if key == name:
            return value.decode("latin-1")
    return None


def token_of(scope) -> Optional[str]:
    """The token a request carries (``?token=`` or the Authorization header), or None. Not the cookie."""
    query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
    if query.get("token"):
        return query["token"][0]
    authorization = _header(scope, b"authorization")
    if authorization and authorization.lower().startswith("token "):
        return authorization[6:].strip()
    return None


def cookies_of(scope) -> dict:
    """The request's cookies, parsed as browsers send them: leniently (Starlette's parser), since other local
    servers' cookies come along and one SimpleCookie cannot parse would hide this page's."""
    cookie = _header(scope, b"cookie")
    return cookie_parser(cookie) if cookie else {}


def is_shell(scope) -> bool:
    """The page's static shell (its HTML, scripts and styles): what the cookie alone may fetch."""
    path = scope.get("path", "")
    return scope["type"] == "http" and scope["method"] in ("GET", "HEAD") and (
        path == "/" or path.startswith("/static/"))


class TokenMiddleware:
    def __init__(self, app, token: str, origins: Iterable[str], port: int, hosts: Iterable[str]):
        if not token:
            raise ValueError("the web page needs a token")
        self.app, self.token, self.origins = app, token, set(origins)
        self.port, self.hosts = port, {h.lower() for h in hosts}
        self.cookie = cookie_value(token, port)

    def _valid(self, given: Optional[str], expected: str) -> bool:
        return given is not None and hmac.compare_digest(given.encode(), expected.encode())

    def _authorized(self, scope) -> bool:
        given = token_of(scope)
        if given is not None:  # a wrong token is refused, whatever cookie comes with it
            return self._valid(given, self.token)
        if is_shell(scope):
            jar = cookies_of(scope)
            return any(self._valid(jar.get(cookie_name(self.port, secure)), self.cookie) for secure in (False, True))
        return False

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        host = (_header(scope, b"host") or "").lower()
        origin = _header(scope, b"origin")
        if scope["type"] == "websocket":
            if host not in self.hosts or not self._valid(token_of(scope), self.token) or origin not in self.origins:
                await receive()  # the websocket.connect message
                # Closed before the handshake completes: the server answers HTTP 403 and no socket opens.
                await send({"type": "websocket.close", "code": 1008})
                return
            return await self.app(scope, receive, send)

        async def send_with_headers(message):
            if message["type"] == "http.response.start":
                present = {key.lower() for key, _ in message.get("headers", [])}
                message = dict(message, headers=list(message.get("headers", [])) + [
                    (key, value) for key, value in SECURITY_HEADERS if key not in present])
            await send(message)

        if host not in self.hosts:
            # DNS rebinding: a name the attacker controls, resolved to 127.0.0.1, reaches this port with its own
            # Host. Refused before anything else (the browser would call the page same-origin with it).
            return await _plain(send_with_headers, 403, f"403: Host {host or '(none)'!r} is not this page's "
                                                        f"(allowed: {', '.join(sorted(self.hosts))}; more with "
                                                        f"the web node's allowed_hosts or allowed_origins)")
        if not self._authorized(scope):
            return await _plain(send_with_headers, 401, "401: token required: open the URL with ?token=... that "
                                                        "the web node printed on its terminal (and wrote to its "
                                                        "0600 file, docs/web.md)")
        if scope["method"] in UNSAFE_METHODS and origin is not None and origin not in self.origins:
            return await _plain(send_with_headers, 403, f"403: requests from Origin {origin} are refused")
        return await self.app(scope, receive, send_with_headers)


async def _plain(send, status: int, text: str) -> None:
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"text/plain; charset=utf-8"), (b"cache-control", b"no-store")]})
    await send({"type": "http.response.body", "body": text.encode()})
