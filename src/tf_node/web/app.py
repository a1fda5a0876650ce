"""The page's HTTP and websocket server (Starlette, served by uvicorn): ROS-free, given a hub, the TF
files, the checkpoint folder and the commands. :func:`build_app` is what the unit tests drive with Starlette's
TestClient. A body it cannot take (not UTF-8, not JSON, nested too deeply, not an object, a lone surrogate, a
key a command does not take) is a 400 naming the problem, and nothing is called or written."""
from __future__ import annotations

import asyncio
import json
import os
from typing import Any, Dict, List, Protocol, Tuple

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from tf_node.web.checkpoints import CheckpointFolder, CheckpointMissing, CheckpointRefused
from tf_node.web.config import WebConfig
from tf_node.web.files import FileRefused, LinkRefused, TfFiles
from tf_node.web.hub import Hub
from tf_node.web.security import TokenMiddleware, allowed_hosts, cookie_name, cookie_value, own_origins

STATIC_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
VENDOR_FILES = ("editor.js", "uPlot.iife.min.js", "uPlot.min.css")
CHECKPOINT_COMMANDS = ("save_checkpoint", "load_checkpoint")
MAX_COMMAND_BYTES = 262144
"""A command body is a name at most; a bigger one is refused with 413 before it is parsed."""


class BadBody(ValueError):
    """A request body the server cannot take (400 with this message)."""


def json_object(body: bytes, what: str) -> Dict[str, Any]:
    """The JSON object a body holds; BadBody naming the problem (not UTF-8, not JSON, too deep, not an
    object). An empty body is an empty object."""
    if not body:
        return {}
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as error:
        raise BadBody(f"the body is not UTF-8 (byte 0x{body[error.start]:02x} at offset {error.start}); "
                      f"send JSON: {what}") from None
    try:
        value = json.loads(text)
    except RecursionError:
        raise BadBody(f"the body's JSON is nested too deeply; send {what}") from None
    except json.JSONDecodeError as error:
        raise BadBody(f"the body is not JSON ({error.msg} at line {error.lineno} column {error.colno}); "
                      f"send {what}") from None
    if not isinstance(value, dict):
        raise BadBody(f"the body must be a JSON object, {what}, not a JSON {type(value).__name__}")
    return value


def utf8_text(value: str, what: str) -> str:
    """``value`` if UTF-8 can encode it; BadBody otherwise (JSON's ``\\ud800`` escapes make lone surrogates)."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError as error:
        raise BadBody(f"{what} holds a lone surrogate (U+{ord(value[error.start]):04X} at character "
                      f"{error.start}), which UTF-8 cannot encode") from None
    return value


def _refused(error: Exception, status: int) -> Response:
    return JSONResponse({"error": str(error)}, status_code=status)


class Commands(Protocol):
    """The buttons: tf_node's and bullet_sim's services (:class:`tf_node.web.node.RosCommands`)."""

    def names(self) -> List[str]: ...

    def call(self, name: str, path: str) -> Tuple[bool, str]:
        """Call one; (success, message). ``path``: for the checkpoint commands the file, already checked by
        :class:`CheckpointFolder` (absolute, in checkpoint_path's folder); '' for the others. Blocking: the
        server runs it in a worker thread."""
        ...


def check_vendor(static_dir: str = STATIC_DIR) -> None:
    """The bundled editor and plot library are built by tools/setup.sh; say so instead of serving a blank page."""
    missing = [f for f in VENDOR_FILES if not os.path.isfile(os.path.join(static_dir, "vendor", f))]
    if missing:
        raise FileNotFoundError(f"the page's bundled scripts are missing ({', '.join(missing)} in "
                                f"{static_dir}/vendor): run tools/setup.sh (it bundles CodeMirror and uPlot)")


def build_app(config: WebConfig, files: TfFiles, hub: Hub, commands: Commands, token: str,
              checkpoints: CheckpointFolder, static_dir: str = STATIC_DIR) -> Any:
    check_vendor(static_dir)

    async def index(request: Request) -> Response:
        response = FileResponse(os.path.join(static_dir, "index.html"), headers={"cache-control": "no-store"})
        if "token" in request.query_params:  # valid: the middleware refuses a wrong one
            # The page's script keeps the token in this tab's sessionStorage and drops it from the address bar
            # (history.replaceState). The cookie lets a reload fetch the shell: it is not the token, and one
            # port's cookie leaves another port's alone (docs/web.md, security.py).
            secure = request.url.scheme == "https"
            response.set_cookie(cookie_name(config.port, secure), cookie_value(token, config.port), path="/",
                                httponly=True, samesite="strict", secure=secure)
        return response

    async def list_files(_request: Request) -> Response:
        return JSONResponse({"files": [{"name": f.name} for f in files.listing()], "errors": hub.errors(),
                             "commands": commands.names(), "world": hub.world, "node": config.node,
                             "checkpoints": checkpoint_listing()})

    def checkpoint_listing() -> Dict[str, Any]:
        return {"folder": checkpoints.folder, "default": checkpoints.default_name, "names": checkpoints.listing()}

    async def list_checkpoints(_request: Request) -> Response:
        return JSONResponse(await run_in_threadpool(checkpoint_listing))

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
            files.get(_name(request))
        except FileRefused as error:
            return _refused(error, 404)
        try:
            payload = json_object(body, '{"text": ...}')
            text = payload.get("text")
            if not isinstance(text, str):
                raise BadBody(f'the body must be {{"text": ...}} with the file\'s text as a string, got '
                              f'{"no text" if text is None else type(text).__name__}')
            utf8_text(text, "the text")
        except BadBody as error:
            return _refused(error, 400)
        try:
            await run_in_threadpool(files.write, _name(request), text)
        except FileRefused as error:
            return _refused(error, 404)
        except LinkRefused as error:
            return _refused(error, 403)
        except OSError as error:
            return JSONResponse({"error": f"could not write {_name(request)}: {error}"}, status_code=500)
        return JSONResponse({"saved": _name(request), "bytes": len(text.encode())})

    def bad_command(status: int, message: str) -> Response:
        return JSONResponse({"success": False, "message": message}, status_code=status)

    async def command(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in commands.names():
            return bad_command(404, f"unknown command {name!r}")
        body = await request.body()
        if len(body) > MAX_COMMAND_BYTES:
            return bad_command(413, f"body too large ({len(body)} bytes; a command takes {MAX_COMMAND_BYTES} at most)")
        checkpoint = name in CHECKPOINT_COMMANDS
        try:
            payload = json_object(body, '{"name": "<checkpoint>.pt"}' if checkpoint else "{}")
            allowed = {"name"} if checkpoint else set()
            unknown = sorted(set(payload) - allowed)
            if unknown:
                takes = f'only "name" (a checkpoint in {checkpoints.folder})' if checkpoint else "no arguments"
                raise BadBody(f"{name} takes {takes}, not {', '.join(map(repr, unknown))}")
            path = ""
            if checkpoint:
                checkpoint_name = payload.get("name", "")
                if isinstance(checkpoint_name, str):
                    utf8_text(checkpoint_name, "the checkpoint name")
                find = checkpoints.for_save if name == "save_checkpoint" else checkpoints.for_load
                path = await run_in_threadpool(find, checkpoint_name)
        except (BadBody, CheckpointRefused) as error:
            return bad_command(400, str(error))
        except CheckpointMissing as error:
            return bad_command(404, str(error))
        success, message = await run_in_threadpool(commands.call, name, path)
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

    routes = [Route("/", index), Route("/api/files", list_files), Route("/api/checkpoints", list_checkpoints),
              Route("/api/file", read_file, methods=["GET"]), Route("/api/file", write_file, methods=["PUT"]),
              Route("/api/command/{name}", command, methods=["POST"]), Route("/api/camera.jpg", camera),
              Route("/api/snapshot", snapshot), WebSocketRoute("/ws", events),
              Mount("/static", StaticFiles(directory=static_dir), name="static")]
    app = Starlette(routes=routes)
    origins = own_origins(config.host, config.port, config.allowed_origins)
    return TokenMiddleware(app, token, origins, config.port,
                           allowed_hosts(config.host, config.port, origins, config.allowed_hosts))


def _jpeg(width: int, height: int, rgb: bytes) -> bytes:
    import cv2  # opencv-python-headless, already a dependency; only the camera needs it
    import numpy as np

    image = np.frombuffer(rgb, np.uint8).reshape(height, width, 3)
    ok, encoded = cv2.imencode(".jpg", image[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, 85])
    if not ok:
        raise ValueError("the camera frame could not be encoded")
    return encoded.tobytes()
