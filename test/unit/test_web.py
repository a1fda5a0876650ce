"""The web page's server without ROS: token on every request and the websocket, Origin checks, only the
listed TF files (no traversal), atomic saves, the hub's error markers. Starlette's TestClient, no master."""
from __future__ import annotations

import ast
import io
import os
import stat
import zipfile
from http.cookies import SimpleCookie

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from tf_node.transfer.errors import FlawedRecord
from tf_node.web.app import build_app
from tf_node.web.checkpoints import CheckpointFolder
from tf_node.web.config import WebConfig, load_web_config
from tf_node.web.files import FileRefused, LinkRefused, TfFiles
from tf_node.web.hub import Hub, flawed_label
from tf_node.web.security import cookie_name
from tf_node.typed_config import ConfigError

TOKEN = "test-token-1234"
ORIGIN = "http://127.0.0.1:8765"
WS = "ws://127.0.0.1:8765/ws"  # (TestClient's websockets otherwise go to Host "testserver")


class FakeCommands:
    def __init__(self, fail=()):
        self.calls = []
        self.fail = set(fail)

    def names(self):
        return ["start_learning", "stop_learning", "save_checkpoint", "load_checkpoint"]

    def call(self, name, path):
        self.calls.append((name, path))
        return name not in self.fail, f"{name} done"


def fake_checkpoint(path):
    """A file laid out as torch.save writes one (a zip archive with <name>/data.pkl)."""
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("archive/data.pkl", b"\x80\x02}q\x00.")
        archive.writestr("archive/version", b"3\n")


@pytest.fixture
def setup(tmp_path):
    config_dir = tmp_path / "config"
    config_dir.mkdir()
    tf = tmp_path / "tfs" / "my_tf.py"
    tf.parent.mkdir()
    tf.write_text("x = 1\n")
    os.chmod(tf, 0o640)
    secret = tmp_path / "secret.py"
    secret.write_text("SECRET = 42\n")
    (config_dir / "local.py").write_text("y = 2\n")
    files = TfFiles([str(tf), "local.py"], str(config_dir))
    hub = Hub(files.name_of)
    commands = FakeCommands(fail={"save_checkpoint"})
    checkpoints = CheckpointFolder(str(tmp_path / "checkpoints" / "node.pt"))
    app = build_app(WebConfig(), files, hub, commands, TOKEN, checkpoints)
    client = TestClient(app, base_url="http://127.0.0.1:8765")
    return client, files, hub, commands, tf, secret


def authed(client):
    client.headers["Authorization"] = f"token {TOKEN}"
    return client


@pytest.mark.parametrize("path", ["/", "/api/files", "/api/file?name=local.py", "/api/snapshot",
                                  "/static/app.js", "/static/vendor/editor.js", "/api/camera.jpg",
                                  "/api/checkpoints"])
def test_every_route_needs_the_token(setup, path):
    client = setup[0]
    response = client.get(path)
    assert response.status_code == 401
    assert "token" in response.text
    assert client.get(path, headers={"Authorization": "token wrong"}).status_code == 401
    assert client.get(path, headers={"Authorization": f"token {TOKEN}"}).status_code in (200, 204)


def test_a_put_and_a_command_without_token_change_nothing(setup):
    client, _, _, commands, tf, _ = setup
    assert client.put("/api/file?name=local.py", json={"text": "evil()\n"}).status_code == 401
    assert client.post("/api/command/stop_learning").status_code == 401
    assert commands.calls == []


def _set_cookies(response):
    jar = SimpleCookie()
    for header in response.headers.get_list("set-cookie"):
        jar.load(header)
    return jar


def test_token_url_sets_a_port_named_cookie_that_is_not_the_token(setup):
    client = setup[0]
    response = client.get(f"/?token={TOKEN}", follow_redirects=False)
    assert response.status_code == 200 and "app.js" in response.text  # the page drops ?token= itself
    header = response.headers["set-cookie"]
    assert TOKEN not in header, "a cookie goes to every server on this host: it must not be the token"
    cookie = _set_cookies(response)["tf_node_web_8765"]
    assert cookie["httponly"] and cookie["samesite"].lower() == "strict" and cookie["path"] == "/"
    assert client.get("/").status_code == 200  # a reload fetches the shell with the cookie
    assert client.get("/static/app.js").status_code == 200


def test_the_cookie_alone_opens_nothing_but_the_shell(setup):
    """Browsers send a cookie to every port of the host: what another local server gets must be worthless."""
    client, _, _, commands, _, _ = setup
    client.get(f"/?token={TOKEN}")
    assert client.cookies.get("tf_node_web_8765")
    for path in ["/api/files", "/api/file?name=local.py", "/api/snapshot", "/api/camera.jpg", "/api/checkpoints"]:
        assert client.get(path).status_code == 401, path
    assert client.put("/api/file?name=local.py", json={"text": "evil()\n"}).status_code == 401
    assert client.post("/api/command/stop_learning", headers={"origin": ORIGIN}).status_code == 401
    with pytest.raises(WebSocketDisconnect):
        with client.websocket_connect(WS, headers={"origin": ORIGIN}):
            pass
    assert commands.calls == []
    # a wrong token is refused even with a good cookie
    assert client.get("/?token=wrong").status_code == 401


def test_two_pages_in_one_browser_both_stay_logged_in(tmp_path):
    """A browser keeps cookies per host, not per port, and sends them all to every port: each page's cookie
    has its own name, so opening the second page leaves the first one's alone."""
    pages = {}
    for port, token in [(8765, "token-of-page-a"), (8766, "token-of-page-b")]:
        tf = tmp_path / f"tf_{port}.py"
        tf.write_text("x = 1\n")
        files = TfFiles([str(tf)], "")
        app = build_app(WebConfig(port=port), files, Hub(files.name_of), FakeCommands(), token,
                        CheckpointFolder(str(tmp_path / "c.pt")))
        pages[port] = (TestClient(app, base_url=f"http://127.0.0.1:{port}"), token)
    browser = {}  # the browser's cookies of host 127.0.0.1 (any port), by name

    def visit(port, path):
        client, _ = pages[port]
        client.cookies.clear()
        header = "; ".join(f"{k}={v}" for k, v in browser.items())
        response = client.get(path, headers={"cookie": header} if header else {})
        browser.update({k: m.value for k, m in _set_cookies(response).items()})
        return response

    assert visit(8765, "/?token=token-of-page-a").status_code == 200
    assert visit(8766, "/?token=token-of-page-b").status_code == 200
    assert sorted(browser) == [cookie_name(8765), cookie_name(8766)]
    assert visit(8765, "/").status_code == 200 and visit(8766, "/").status_code == 200  # reloads, both
    assert visit(8765, "/static/app.js").status_code == 200
    # another local server's cookie that Python's SimpleCookie cannot parse hides neither page's
    browser = {"other app": '{"a": [1, 2]}', **browser}
    assert visit(8765, "/").status_code == 200 and visit(8766, "/").status_code == 200


def test_https_gets_a_host_prefixed_secure_cookie(setup):
    _, files, hub, commands, _, _ = setup
    app = build_app(WebConfig(), files, hub, commands, TOKEN, CheckpointFolder("/tmp/x.pt"))
    client = TestClient(app, base_url="https://127.0.0.1:8765")
    response = client.get(f"/?token={TOKEN}")
    cookie = _set_cookies(response)["__Host-tf_node_web_8765"]
    assert cookie["secure"] and cookie["httponly"] and cookie["path"] == "/" and not cookie["domain"]
    assert client.get("/").status_code == 200


def test_only_the_listed_files_are_readable(setup):
    client = authed(setup[0])
    names = [f["name"] for f in client.get("/api/files").json()["files"]]
    assert names[1] == "local.py" and names[0].endswith("my_tf.py")
    assert client.get("/api/file", params={"name": "local.py"}).json()["text"] == "y = 2\n"
    for name in ["../secret.py", "../tfs/my_tf.py", "local.py/../../secret.py", "/etc/passwd",
                 str(setup[5]), "my_tf.py", "", "%2e%2e/secret.py"]:
        response = client.get("/api/file", params={"name": name})
        assert response.status_code == 404, name
        assert "not one of the node's transfer.files" in response.json()["error"]


def test_traversal_and_unlisted_writes_are_refused(setup):
    client, _, _, _, _, secret = setup
    client = authed(client)
    for name in ["../secret.py", str(secret), "new_file.py"]:
        assert client.put("/api/file", params={"name": name}, json={"text": "x\n"}).status_code == 404
    assert secret.read_text() == "SECRET = 42\n"
    assert not (secret.parent / "config" / "new_file.py").exists()


def test_save_is_atomic_and_keeps_the_mode(setup, monkeypatch):
    client, files, _, _, tf, _ = setup
    client = authed(client)
    name = files.listing()[0].name
    replaced = []
    real_replace = os.replace
    monkeypatch.setattr(os, "replace", lambda a, b: (replaced.append((a, b)), real_replace(a, b))[1])
    response = client.put("/api/file", params={"name": name}, json={"text": "x = 2  # edited\n"})
    assert response.status_code == 200
    assert tf.read_text() == "x = 2  # edited\n"
    assert len(replaced) == 1 and replaced[0][1] == str(tf) and os.path.dirname(replaced[0][0]) == str(tf.parent)
    assert stat.S_IMODE(os.stat(tf).st_mode) == 0o640
    assert sorted(os.listdir(tf.parent)) == ["my_tf.py"]  # no temp file left


def test_a_failed_write_leaves_the_file_and_no_temp(setup, monkeypatch):
    _, files, _, _, tf, _ = setup

    def fail(*_):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        files.write(files.listing()[0].name, "half")
    assert tf.read_text() == "x = 1\n" and sorted(os.listdir(tf.parent)) == ["my_tf.py"]


def test_bad_bodies_are_refused_with_the_reason(setup):
    client = authed(setup[0])
    assert client.put("/api/file?name=local.py", content=b"not json").status_code == 400
    assert client.put("/api/file?name=local.py", json={"text": 3}).status_code == 400
    big = client.put("/api/file?name=local.py", json={"text": "#" * 1_100_000})
    assert big.status_code == 413 and "max_file_bytes" in big.json()["error"]


def test_commands_reach_the_services_and_unknown_ones_are_refused(setup, tmp_path):
    client, _, _, commands, _, _ = setup
    client = authed(client)
    assert client.post("/api/command/stop_learning", headers={"origin": ORIGIN}).json() == {
        "success": True, "message": "stop_learning done"}
    failed = client.post("/api/command/save_checkpoint", json={"name": ""})  # the service says no
    assert failed.status_code == 502 and failed.json()["success"] is False
    assert client.post("/api/command/rm_rf").status_code == 404
    assert client.post("/api/command/stop_learning", headers={"origin": "http://evil.example"}).status_code == 403
    assert commands.calls == [("stop_learning", ""), ("save_checkpoint", str(tmp_path / "checkpoints" / "node.pt"))]


def test_websocket_needs_token_and_own_origin(setup):
    client = setup[0]
    with pytest.raises(WebSocketDisconnect):  # no token
        with client.websocket_connect(WS, headers={"origin": ORIGIN}):
            pass
    client = authed(client)
    for origin in ["http://evil.example", "http://127.0.0.1:9999", None]:
        headers = {"origin": origin} if origin else {}
        with pytest.raises(WebSocketDisconnect):
            with client.websocket_connect(WS, headers=headers):
                pass
    with client.websocket_connect(WS, headers={"origin": "http://localhost:8765"}) as socket:
        assert socket.receive_json()["type"] == "snapshot"


def test_websocket_sends_snapshot_then_events(setup):
    client, files, hub, _, tf, _ = setup
    client = authed(client)
    hub.on_value("loss", 0.5)
    with client.websocket_connect(WS, headers={"origin": ORIGIN}) as socket:
        first = socket.receive_json()
        assert first["series"]["loss"][1] == [0.5]
        hub.on_value("loss", 0.25)
        hub.on_tf_error(str(tf), "", 3, 5, "compile", "error", "SyntaxError: invalid syntax")
        batch = socket.receive_json()
        assert batch["type"] == "batch"
        kinds = [e["type"] for e in batch["events"]]
        assert kinds == ["point", "errors"]
        assert batch["events"][1]["errors"][0]["file"] == files.listing()[0].name
        assert batch["events"][1]["errors"][0]["line"] == 3


def test_flawed_label_is_what_tf_node_lists():
    for record in [FlawedRecord("/a/b/tf.py", "", "compile", "SyntaxError: x", 12, 4),
                   FlawedRecord("/a/tf.py", "drive", "runtime", "ValueError: y", 0),
                   FlawedRecord("/a/tf.py", "drive", "runtime", "ZeroDivisionError: z", 7)]:
        assert flawed_label(record.file, record.function, record.line, record.kind, record.message) == str(record)


def test_hub_markers_clear_when_status_no_longer_lists_them(tmp_path):
    tf = tmp_path / "tf.py"
    tf.write_text("")
    files = TfFiles([str(tf)], "")
    now = [100.0]
    hub = Hub(files.name_of, clock=lambda: now[0])
    hub.on_tf_error(str(tf), "", 3, 1, "compile", "error", "SyntaxError: bad")
    label = flawed_label(str(tf), "", 3, "compile", "SyntaxError: bad")
    hub.on_status({"flawed": []})  # computed before the error was recorded: the marker stays (grace)
    assert [e["line"] for e in hub.errors()] == [3]
    hub.on_status({"flawed": [label]})
    hub.on_status({"flawed": [label]})
    assert len(hub.errors()) == 1
    hub.on_status({"flawed": []})  # confirmed, then gone: fixed
    assert hub.errors() == []
    hub.on_tf_error(str(tf), "", 9, 1, "compile", "error", "SyntaxError: other")
    now[0] += Hub.UNCONFIRMED_GRACE_S + 1
    hub.on_status({"flawed": []})  # never confirmed and old: dropped
    assert hub.errors() == []
    hub.on_tf_error("/elsewhere/other.py", "", 1, 0, "compile", "error", "x")
    assert hub.errors() == []  # not a file of the page


def test_hub_since_falls_back_to_a_snapshot():
    hub = Hub(lambda path: "", max_events=5)
    seq, _ = hub.snapshot()
    for i in range(3):
        hub.on_value("replay_size", i)
    seq2, events = hub.since(seq)
    assert [e["v"] for e in events] == [0, 1, 2] and hub.since(seq2) == (seq2, [])
    for i in range(10):
        hub.on_value("replay_size", i)
    _, events = hub.since(seq2)
    assert [e["type"] for e in events] == ["snapshot"] and events[0]["series"]["replay_size"][1][-1] == 9
    with pytest.raises(KeyError, match="unknown series"):
        hub.on_value("nope", 1)


def test_hub_path_keeps_points_a_step_apart():
    hub = Hub(lambda path: "")
    for x in [0.0, 0.001, 0.005, 0.03, 0.031, 0.2]:
        hub.on_pose(x, 0.0)
    assert [p[0] for p in hub.snapshot()[1]["path"]] == [0.0, 0.03, 0.2]


def test_files_missing_and_config_errors_name_the_culprit(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.py"):
        TfFiles(["nope.py"], str(tmp_path))
    with pytest.raises(ConfigError, match="port"):
        load_web_config({"port": 0})
    with pytest.raises(ConfigError, match="unknown key"):
        load_web_config({"prot": 1})
    with pytest.raises(ConfigError, match="node"):
        load_web_config({"node": "tf_node"})
    with pytest.raises(FileRefused):
        TfFiles([], "").get("../x")


def test_camera_frame_is_served_as_jpeg(setup):
    import cv2
    import numpy as np

    client, _, hub, _, _, _ = setup
    client = authed(client)
    assert client.get("/api/camera.jpg").status_code == 204  # no frame yet
    frame = np.zeros((48, 64, 3), np.uint8)
    frame[:, :32] = (255, 0, 0)  # left half red (rgb8)
    hub.on_camera(64, 48, frame.tobytes())
    response = client.get("/api/camera.jpg")
    assert response.status_code == 200 and response.headers["content-type"] == "image/jpeg"
    image = cv2.imdecode(np.frombuffer(response.content, np.uint8), cv2.IMREAD_COLOR)  # BGR
    assert image.shape == (48, 64, 3)
    assert image[24, 10, 2] > 200 and image[24, 10, 0] < 60  # red stays red (rgb8 -> BGR for the encoder)
    assert image[24, 50].max() < 60


def test_errors_from_before_the_page_come_from_the_status(tmp_path):
    """~tf_errors latches only its last record: older ones listed in ~status still become markers."""
    tf, other = tmp_path / "tf.py", tmp_path / "b" / "tf.py"
    tf.write_text("")
    other.parent.mkdir()
    other.write_text("")
    files = TfFiles([str(tf)], "")
    hub = Hub(files.name_of, names_by_base=files.names_by_base)
    records = [FlawedRecord(str(tf), "drive", "runtime", "ZeroDivisionError: division by zero: x/0", 12),
               FlawedRecord(str(tf), "", "compile", "SyntaxError: invalid syntax", 3, 7),
               FlawedRecord(str(tmp_path / "elsewhere.py"), "", "import", "ImportError: no", 0)]
    hub.on_status({"flawed": [str(r) for r in records]})
    assert [(e["line"], e["function"], e["kind"], e["message"]) for e in hub.errors()] == [
        (3, "", "compile", "SyntaxError: invalid syntax"),
        (12, "drive", "runtime", "ZeroDivisionError: division by zero: x/0")]
    hub.on_status({"flawed": [str(records[1])]})  # the runtime error was fixed
    assert [e["line"] for e in hub.errors()] == [3]
    # two files of one base name: the label cannot say which, so no marker is guessed
    both = TfFiles([str(tf), str(other)], "")
    ambiguous = Hub(both.name_of, names_by_base=both.names_by_base)
    ambiguous.on_status({"flawed": [str(records[1])]})
    assert ambiguous.errors() == []


# -- checkpoints: names in checkpoint_path's folder, never a path (issue 28, 2) ---------------------------------
def test_checkpoints_are_names_in_the_folder_of_checkpoint_path(setup, tmp_path):
    client, _, _, commands, _, _ = setup
    client = authed(client)
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    assert client.post("/api/command/save_checkpoint", json={"name": "run1.pt"}).status_code == 502  # (fake: no)
    fake_checkpoint(folder / "run1.pt")
    assert client.post("/api/command/load_checkpoint", json={"name": "run1.pt"}).json()["success"] is True
    assert client.post("/api/command/load_checkpoint", json={}).status_code == 404  # node.pt: not there yet
    run1 = str(folder / "run1.pt")
    assert commands.calls == [("save_checkpoint", run1), ("load_checkpoint", run1)]


@pytest.mark.parametrize("name", ["../evil.pt", "/any/existing/file", "/etc/passwd", "sub/x.pt", "..", ".", "",
                                  ".hidden.pt", "notes.txt", ".pt", "a\\b.pt", "x.pt\0", 5, None, ["a.pt"],
                                  {"a": 1}, True, "x" * 300 + ".pt"])
def test_checkpoint_names_that_are_paths_or_not_strings_are_refused(setup, tmp_path, name):
    client, _, _, commands, _, secret = setup
    client = authed(client)
    if name == "":  # the default name: refused for a save over a file that is not a checkpoint
        (tmp_path / "checkpoints").mkdir()
        (tmp_path / "checkpoints" / "node.pt").write_text("not a checkpoint")
    for command in ("save_checkpoint", "load_checkpoint"):
        response = client.post(f"/api/command/{command}", json={"name": name})
        if name == "" and command == "load_checkpoint":
            assert response.status_code == 400 and "not a tf_node checkpoint" in response.json()["message"]
            continue
        assert response.status_code == 400, (command, name, response.text)
        assert response.json()["success"] is False and response.json()["message"]
    assert commands.calls == [] and secret.read_text() == "SECRET = 42\n"


def test_the_old_path_argument_is_refused_not_honoured(setup):
    client, _, _, commands, _, secret = setup
    client = authed(client)
    for body in [{"path": str(secret)}, {"path": 5}, {"name": "a.pt", "path": "/x"}]:
        response = client.post("/api/command/save_checkpoint", json=body)
        assert response.status_code == 400 and "only \"name\"" in response.json()["message"]
    assert commands.calls == [] and secret.read_text() == "SECRET = 42\n"


def test_checkpoint_load_of_a_file_that_is_no_checkpoint_says_so(setup, tmp_path):
    client, _, _, commands, _, _ = setup
    client = authed(client)
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    (folder / "passwd.pt").write_text("root:x:0:0:root:/root:/bin/bash\n")  # torch.load: "IndexError"
    response = client.post("/api/command/load_checkpoint", json={"name": "passwd.pt"})
    assert response.status_code == 400
    assert "is not a tf_node checkpoint" in response.json()["message"] and "IndexError" not in response.text
    missing = client.post("/api/command/load_checkpoint", json={"name": "nope.pt"})
    assert missing.status_code == 404 and "no checkpoint 'nope.pt'" in missing.json()["message"]
    # an existing file that is not a checkpoint is never overwritten
    assert client.post("/api/command/save_checkpoint", json={"name": "passwd.pt"}).status_code == 400
    assert (folder / "passwd.pt").read_text().startswith("root:")
    assert commands.calls == []


def test_checkpoint_links_out_of_the_folder_are_refused_and_unlisted(setup, tmp_path):
    client, _, _, commands, _, secret = setup
    client = authed(client)
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    outside = tmp_path / "outside.pt"
    fake_checkpoint(outside)
    os.symlink(outside, folder / "link.pt")
    fake_checkpoint(folder / "old.pt")
    os.utime(folder / "old.pt", (1, 1))
    fake_checkpoint(folder / "new.pt")
    (folder / ".tmp-x.pt").write_text("")
    (folder / "node.yaml").write_text("")
    for command in ("save_checkpoint", "load_checkpoint"):
        response = client.post(f"/api/command/{command}", json={"name": "link.pt"})
        assert response.status_code == 400 and "symbolic link out of" in response.json()["message"]
    listing = client.get("/api/checkpoints").json()
    assert listing == {"folder": str(folder), "default": "node.pt", "names": ["new.pt", "old.pt"]}
    assert client.get("/api/files").json()["checkpoints"] == listing
    assert commands.calls == []


def test_an_unreadable_checkpoint_is_refused_with_the_reason(setup, tmp_path, monkeypatch):
    client, _, _, commands, _, _ = setup
    client = authed(client)
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    fake_checkpoint(folder / "locked.pt")
    real_open = open

    def deny(path, *args, **kwargs):  # (chmod 000 does not stop root, who may run the tests)
        if str(path).endswith("locked.pt"):
            raise PermissionError(13, "Permission denied", str(path))
        return real_open(path, *args, **kwargs)
    monkeypatch.setattr("builtins.open", deny)
    response = client.post("/api/command/load_checkpoint", json={"name": "locked.pt"})
    assert response.status_code == 400 and "cannot be read (Permission denied)" in response.json()["message"]
    assert commands.calls == []


# -- malformed bodies: 400 naming the problem (issue 28, 3) -------------------------------------------------
@pytest.mark.parametrize("body, problem", [
    (b"{not json", "not JSON"), (b"\xff\xfe{}", "not UTF-8"), (b"[]", "JSON object"), (b'"a.pt"', "JSON object"),
    (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"), (b'{"name": "\\ud800.pt"}', "lone surrogate"),
    (b'{"name": ' + b"[" * 100_000 + b"]" * 100_000 + b"}", "nested too deeply")])
def test_malformed_command_bodies_are_400_naming_the_problem(setup, body, problem):
    client, _, _, commands, _, _ = setup
    client = authed(client)
    response = client.post("/api/command/save_checkpoint", content=body, headers={"content-type": "application/json"})
    assert response.status_code == 400 and problem in response.json()["message"], response.text
    assert commands.calls == []


def test_a_command_without_arguments_refuses_arguments(setup):
    client, _, _, commands, _, _ = setup
    client = authed(client)
    response = client.post("/api/command/stop_learning", json={"path": "/x"})
    assert response.status_code == 400 and "takes no arguments" in response.json()["message"]
    assert client.post("/api/command/stop_learning", json={}).status_code == 200
    big = client.post("/api/command/stop_learning", content=b" " * 300_000)
    assert big.status_code == 413
    assert commands.calls == [("stop_learning", "")]


@pytest.mark.parametrize("body, problem", [
    (b'{"text":"x = \\ud800\\n"}', "lone surrogate (U+D800"), (b"\xff{}", "not UTF-8"),
    (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    (b'{"text": ' + b"[" * 100_000 + b"]" * 100_000 + b"}", "nested too deeply"), (b"[]", "JSON object"),
    (b'{"text": 3}', "as a string"), (b"{}", "no text")])
def test_malformed_file_saves_are_400_and_leave_the_file(setup, body, problem):
    client = authed(setup[0])
    response = client.put("/api/file?name=local.py", content=body, headers={"content-type": "application/json"})
    assert response.status_code == 400 and problem in response.json()["error"], response.text
    assert client.get("/api/file?name=local.py").json()["text"] == "y = 2\n"
    assert client.put("/api/file?name=nope.py", content=body).status_code == 404  # the name first


# -- headers: Host allow-list, framing, sniffing (issue 28, 4) ----------------------------------------------
def test_a_foreign_host_is_refused_before_the_token(setup):
    client = authed(setup[0])
    for host in ["evil.example:8791", "evil.example:8765", "127.0.0.1:9999", "localhost", "127.0.0.1.evil.example:8765",
                 ""]:
        response = client.get("/api/files", headers={"host": host})
        assert response.status_code == 403 and "Host" in response.text, host
        assert response.headers["x-frame-options"] == "DENY"
    with pytest.raises(WebSocketDisconnect):
        with client.websocket_connect("ws://evil.example:8765/ws", headers={"origin": ORIGIN}):
            pass
    for host in ["127.0.0.1:8765", "localhost:8765", "[::1]:8765", "LOCALHOST:8765"]:
        assert client.get("/api/files", headers={"host": host}).status_code == 200, host


def test_the_configured_host_and_the_allowed_origins_hosts_are_served(tmp_path):
    tf = tmp_path / "tf.py"
    tf.write_text("")
    files = TfFiles([str(tf)], "")
    config = WebConfig(host="myhost.lan", port=8800, allowed_origins=["http://localhost:9000"],
                       allowed_hosts=["tunnel.example:443"])
    client = TestClient(build_app(config, files, Hub(files.name_of), FakeCommands(), TOKEN,
                                  CheckpointFolder(str(tmp_path / "c.pt"))), base_url="http://myhost.lan:8800")
    client = authed(client)
    for host, status in [("myhost.lan:8800", 200), ("localhost:9000", 200), ("tunnel.example:443", 200),
                         ("127.0.0.1:8800", 200), ("localhost:8765", 403), ("myhost.lan:9000", 403)]:
        assert client.get("/api/files", headers={"host": host}).status_code == status, host
    wildcard = load_web_config({"host": "0.0.0.0"})
    client = TestClient(build_app(wildcard, files, Hub(files.name_of), FakeCommands(), TOKEN,
                                  CheckpointFolder(str(tmp_path / "c.pt"))), base_url="http://127.0.0.1:8765")
    assert authed(client).get("/api/files", headers={"host": "0.0.0.0:8765"}).status_code == 403


@pytest.mark.parametrize("path, status", [("/", 200), ("/static/app.js", 200), ("/api/files", 200), ("/nope", 404),
                                          ("/api/file?name=../x", 404), ("/api/camera.jpg", 204)])
def test_every_answer_forbids_framing_and_sniffing(setup, path, status):
    client = setup[0]
    for response, expected in [(client.get(path), 401), (authed(client).get(path), status)]:
        assert response.status_code == expected
        assert response.headers["x-frame-options"] == "DENY"
        assert response.headers["content-security-policy"] == "frame-ancestors 'none'"
        assert response.headers["x-content-type-options"] == "nosniff"
        assert response.headers["referrer-policy"] == "no-referrer"
    if path == "/static/app.js":  # nosniff needs the right types
        assert "javascript" in response.headers["content-type"]


# -- the token URL: never in a ROS log (issue 28, 5) --------------------------------------------------------
class Terminal(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_the_token_url_goes_to_a_0600_file_and_the_terminal_never_to_the_log(tmp_path, setup):
    from tf_node.web.node import announce

    files = setup[1]
    folder = tmp_path / "ros_home" / "tf_node_web"
    config = WebConfig(port=8777)
    for tty in (True, False):
        terminal = Terminal(tty)
        line, path = announce(config, TOKEN, files, str(folder), terminal)
        assert TOKEN not in line and path in line and "http://127.0.0.1:8777/" in line
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o600 and stat.S_IMODE(os.stat(folder).st_mode) == 0o700
        with open(path) as stream:
            assert stream.read() == f"http://127.0.0.1:8777/?token={TOKEN}\n"
        # roslaunch's output="screen" is the user's terminal; a pipe or a file (output="log": mode 0644) is not
        assert (f"?token={TOKEN}" in terminal.getvalue()) is tty
    assert sorted(os.listdir(folder)) == ["page-8777.url"]  # no temp file left
    for host, url in [("0.0.0.0", "http://127.0.0.1:8778/"), ("::", "http://[::1]:8778/"),
                      ("::1", "http://[::1]:8778/"), ("myhost.lan", "http://myhost.lan:8778/")]:
        _, path = announce(WebConfig(host=host, port=8778), TOKEN, files, str(folder), Terminal(False))
        with open(path) as stream:
            assert stream.read() == f"{url}?token={TOKEN}\n"  # a URL whose Host the page serves


def test_no_ros_log_call_of_the_web_node_formats_the_token():
    """rospy's log calls reach rosout.log, the node's log and /rosout (all readable by others)."""
    import tf_node.web.node as node

    with open(node.__file__) as stream:
        tree = ast.parse(stream.read())
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)
             and isinstance(n.func.value, ast.Name) and n.func.value.id == "rospy" and n.func.attr.startswith("log")]
    assert len(calls) >= 5
    for call in calls:
        names = {n.id for arg in call.args for n in ast.walk(arg) if isinstance(n, ast.Name)}
        assert not names & {"token", "url"}, f"line {call.lineno}: a rospy log call formats the token"


# -- symbolic links: written through inside the TF folders, refused outside (issue 28, 6) --------------------
def test_a_symlinked_tf_is_written_through_and_stays_a_link(tmp_path, monkeypatch):
    config_dir = tmp_path / "config"
    versions = config_dir / "versions"
    versions.mkdir(parents=True)
    (versions / "v1.py").write_text("x = 1\n")
    (versions / "v2.py").write_text("x = 2\n")
    link = config_dir / "tf.py"
    os.symlink("versions/v1.py", link)
    files = TfFiles(["tf.py"], str(config_dir))
    replaced = []
    real_replace = os.replace
    monkeypatch.setattr(os, "replace", lambda a, b: (replaced.append((a, b)), real_replace(a, b))[1])
    files.write("tf.py", "x = 10\n")
    assert os.path.islink(link) and (versions / "v1.py").read_text() == "x = 10\n" and link.read_text() == "x = 10\n"
    assert replaced[0][1] == str(versions / "v1.py") and os.path.dirname(replaced[0][0]) == str(versions)
    # the link re-pointed while the page runs: the save follows it, as tf_node's next read does
    link.unlink()
    os.symlink("versions/v2.py", link)
    files.write("tf.py", "x = 20\n")
    assert (versions / "v2.py").read_text() == "x = 20\n" and (versions / "v1.py").read_text() == "x = 10\n"
    assert files.name_of(str(versions / "v2.py")) == "tf.py" and files.name_of(str(link)) == "tf.py"
    assert sorted(os.listdir(versions)) == ["v1.py", "v2.py"]


def test_a_symlinked_tf_leading_out_of_the_tf_folders_is_refused(setup, tmp_path):
    client, files, _, _, tf, secret = setup
    client = authed(client)
    outside = tmp_path / "elsewhere" / "tf.py"
    outside.parent.mkdir()
    outside.write_text("z = 1\n")
    link = tmp_path / "config" / "outer.py"
    os.symlink(outside, link)
    files = TfFiles(["outer.py"], str(tmp_path / "config"))
    with pytest.raises(LinkRefused, match="outside the TF folders"):
        files.write("outer.py", "evil()\n")
    app = build_app(WebConfig(), files, Hub(files.name_of), FakeCommands(), TOKEN, CheckpointFolder("/tmp/c.pt"))
    response = authed(TestClient(app, base_url="http://127.0.0.1:8765")).put(
        "/api/file?name=outer.py", json={"text": "evil()\n"})
    assert response.status_code == 403 and f"symbolic link to {outside}" in response.json()["error"]
    assert outside.read_text() == "z = 1\n" and os.path.islink(link)


# -- a page whose ROS side is gone says so; unique node names (issue 28, 8) ---------------------------------
def test_the_ros_side_going_down_reaches_the_page(setup):
    client, _, hub, _, _, _ = setup
    client = authed(client)
    assert hub.snapshot()[1]["ros"] == {"alive": True, "reason": ""}
    with client.websocket_connect(WS, headers={"origin": ORIGIN}) as socket:
        assert socket.receive_json()["ros"]["alive"] is True
        hub.on_ros_down("[/tf_node_web_8765] Reason: new node registered with same name")
        batch = socket.receive_json()
        assert batch["events"] == [{"type": "ros", "ros": {
            "alive": False, "reason": "[/tf_node_web_8765] Reason: new node registered with same name"}}]
    hub.on_ros_down("tf_node_web stopped")  # the first reason stays
    assert hub.snapshot()[1]["ros"]["reason"].endswith("same name")


def test_web_launch_names_the_node_by_its_port():
    import xml.etree.ElementTree as ElementTree

    launch = os.path.join(os.path.dirname(__file__), "..", "..", "launch", "web.launch")
    node = ElementTree.parse(launch).getroot().find("node")
    assert node.get("type") == "tf_node_web" and node.get("name") == "tf_node_web_$(arg port)"


def test_a_running_node_of_the_same_name_is_found_and_a_stale_one_is_not(monkeypatch):
    import threading
    from xmlrpc.server import SimpleXMLRPCServer

    import rosgraph

    from tf_node.web.node import name_in_use

    server = SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False)
    server.register_function(lambda caller: [1, "", 1234], "getPid")
    threading.Thread(target=server.serve_forever, daemon=True).start()
    uri = f"http://127.0.0.1:{server.server_address[1]}/"
    registered = {"/tf_node_web_8765": uri, "/tf_node_web_8766": "http://127.0.0.1:1/"}

    class Master:
        def __init__(self, caller):
            pass

        def lookupNode(self, name):
            if name not in registered:
                raise rosgraph.MasterError("unknown node")
            return registered[name]
    monkeypatch.setattr(rosgraph, "Master", Master)
    try:
        assert name_in_use("/tf_node_web_8765") == uri  # a page runs: the second one must not register
        assert name_in_use("/tf_node_web_8766") is None  # registered, but its process is gone
        assert name_in_use("/tf_node_web_8767") is None
    finally:
        server.shutdown()
