"""The page's HTTP and websocket server (Starlette, served by uvicorn): ROS-free, given a hub, the TF
files and the commands. :func:`build_app` is what the unit tests drive with Starlette's TestClient."""
from __future__ import annotations

import asyncio
import os
from typing import Any, Dict, List, Protocol, Tuple

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, RedirectResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from tf_node.web.config import WebConfig
from tf_node.web.files import FileRefused, TfFiles
from tf_node.web.hub import Hub
from tf_node.web.security import COOKIE, TokenMiddleware, own_origins

STATIC_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
VENDOR_FILES = ("editor.js", "uPlot.iife.min.js", "uPlot.min.css")


class Commands(Protocol):
    """The buttons: tf_node's and bullet_sim's services (:class:`tf_node.web.node.RosCommands`)."""

    def names(self) -> List[str]: ...

    def call(self, name: str, path: str) -> Tuple[bool, str]:
        """Call one; (success, message). Blocking: the server runs it in a worker thread."""
        ...


def check_vendor(static_dir: str = STATIC_DIR) -> None:
    """The bundled editor and plot library are built by tools/setup.sh; say so instead of serving a blank page."""
    missing = [f for f in VENDOR_FILES if not os.path.isfile(os.path.join(static_dir, "vendor", f))]
    if missing:
        raise FileNotFoundError(f"the page's bundled scripts are missing ({', '.join(missing)} in "
                                f"{static_dir}/vendor): run tools/setup.sh (it bundles CodeMirror and uPlot)")


def build_app(config: WebConfig, files: TfFiles, hub: Hub, commands: Commands, token: str,
              static_dir: str = STATIC_DIR) -> Any:
    check_vendor(static_dir)

    async def index(request: Request) -> Response:
        if "token" in request.query_params:
            # Jupyter's way: the token URL sets a cookie, then the address bar drops the token.
            response = RedirectResponse("/", status_code=303)
            response.set_cookie(COOKIE, request.query_params["token"], httponly=True, samesite="strict")
            return response
        return FileResponse(os.path.join(static_dir, "index.html"), headers={"cache-control": "no-store"})

    async def list_files(_request: Request) -> Response:
        return JSONResponse({"files": [{"name": f.name} for f in files.listing()], "errors": hub.errors(),
                             "commands": commands.names(), "world": hub.world})

    def _name(request: Request) -> str:
        return request.query_params.get("name", "")

    async def read_file(request: Request) -> Response:
        try:
            text = await run_in_threadpool(files.read, _name(request))
        except FileRefused as error:
            return JSONResponse({"error": str(error)}, status_code=404)
        return JSONResponse({"name": _name(request), "text": text})

    async def write_file(request: Request) -> Response:
        body = await request.body()
        if len(body) > config.max_file_bytes:
            return JSONResponse({"error": f"file too large ({len(body)} bytes; max_file_bytes "
                                          f"{config.max_file_bytes})"}, status_code=413)
        try:
            payload = await request.json() if body else {}
        except ValueError:
            return JSONResponse({"error": "the body must be JSON: {\"text\": ...}"}, status_code=400)
        text = payload.get("text") if isinstance(payload, dict) else None
        if not isinstance(text, str):
            return JSONResponse({"error": "the body must be JSON: {\"text\": ...}"}, status_code=400)
        try:
            await run_in_threadpool(files.write, _name(request), text)
        except FileRefused as error:
            return JSONResponse({"error": str(error)}, status_code=404)
        except OSError as error:
            return JSONResponse({"error": f"could not write {_name(request)}: {error}"}, status_code=500)
        return JSONResponse({"saved": _name(request), "bytes": len(text.encode())})

    async def command(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in commands.names():
            return JSONResponse({"success": False, "message": f"unknown command {name!r}"}, status_code=404)
        body = await request.body()
        try:
            payload: Dict[str, Any] = (await request.json()) if body else {}
        except ValueError:
            payload = {}
        path = payload.get("path", "") if isinstance(payload, dict) else ""
        success, message = await run_in_threadpool(commands.call, name, str(path or ""))
        return JSONResponse({"success": success, "message": message}, status_code=200 if success else 502)

    async def camera(_request: Request) -> Response:
        frame = hub.camera()
        if frame is None:
            return Response(status_code=204)
        jpeg = await run_in_threadpool(_jpeg, *frame)
        return Response(jpeg, media_type="image/jpeg", headers={"cache-control": "no-store"})

    async def snapshot(_request: Request) -> Response:
        return JSONResponse(hub.snapshot()[1])

    async def events(websocket: WebSocket) -> None:
        await websocket.accept()
        seq, first = hub.snapshot()
        await websocket.send_json(first)
        closed = asyncio.Event()

        async def watch_close() -> None:
            try:
                while True:
                    await websocket.receive_text()  # the page sends nothing; this notices the close
            except (WebSocketDisconnect, RuntimeError):
                closed.set()

        watcher = asyncio.create_task(watch_close())
        try:
            while not closed.is_set():
                try:
                    await asyncio.wait_for(closed.wait(), config.push_period_s)
                except asyncio.TimeoutError:
                    pass
                seq, batch = hub.since(seq)
                if batch and not closed.is_set():
                    await websocket.send_json({"type": "batch", "events": batch})
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            watcher.cancel()

    routes = [Route("/", index), Route("/api/files", list_files),
              Route("/api/file", read_file, methods=["GET"]), Route("/api/file", write_file, methods=["PUT"]),
              Route("/api/command/{name}", command, methods=["POST"]), Route("/api/camera.jpg", camera),
              Route("/api/snapshot", snapshot), WebSocketRoute("/ws", events),
              Mount("/static", StaticFiles(directory=static_dir), name="static")]
    app = Starlette(routes=routes)
    return TokenMiddleware(app, token, own_origins(config.host, config.port, config.allowed_origins))


def _jpeg(width: int, height: int, rgb: bytes) -> bytes:
    import cv2  # opencv-python-headless, already a dependency; only the camera needs it
    import numpy as np

    image = np.frombuffer(rgb, np.uint8).reshape(height, width, 3)
    ok, encoded = cv2.imencode(".jpg", image[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, 85])
    if not ok:
        raise ValueError("the camera frame could not be encoded")
    return encoded.tobytes()
