"""The web page's server without ROS: token on every request and the websocket, Origin checks, only the
listed TF files (no traversal), atomic saves, the hub's error markers. Starlette's TestClient, no master."""
from __future__ import annotations

import os
import stat

import pytest
from starlette.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from tf_node.transfer.errors import FlawedRecord
from tf_node.web.app import build_app
from tf_node.web.config import WebConfig, load_web_config
from tf_node.web.files import FileRefused, TfFiles
from tf_node.web.hub import Hub, flawed_label
from tf_node.typed_config import ConfigError

TOKEN = "test-token-1234"
ORIGIN = "http://127.0.0.1:8765"


class FakeCommands:
    def __init__(self):
        self.calls = []

    def names(self):
        return ["start_learning", "stop_learning", "save_checkpoint"]

    def call(self, name, path):
        self.calls.append((name, path))
        return (name != "save_checkpoint" or bool(path)), f"{name} done"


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
    commands = FakeCommands()
    app = build_app(WebConfig(), files, hub, commands, TOKEN)
    client = TestClient(app, base_url="http://127.0.0.1:8765")
    return client, files, hub, commands, tf, secret


def authed(client):
    client.cookies.set("tf_node_web_token", TOKEN)
    return client


@pytest.mark.parametrize("path", ["/", "/api/files", "/api/file?name=local.py", "/api/snapshot",
                                  "/static/app.js", "/static/vendor/editor.js", "/api/camera.jpg"])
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


def test_token_url_sets_a_strict_cookie_and_drops_the_token_from_the_address(setup):
    client = setup[0]
    response = client.get(f"/?token={TOKEN}", follow_redirects=False)
    assert response.status_code == 303 and response.headers["location"] == "/"
    cookie = response.headers["set-cookie"]
    assert f"tf_node_web_token={TOKEN}" in cookie and "HttpOnly" in cookie and "SameSite=strict" in cookie
    assert client.get("/").status_code == 200  # the cookie now carries it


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


def test_commands_reach_the_services_and_unknown_ones_are_refused(setup):
    client, _, _, commands, _, _ = setup
    client = authed(client)
    assert client.post("/api/command/stop_learning", headers={"origin": ORIGIN}).json() == {
        "success": True, "message": "stop_learning done"}
    failed = client.post("/api/command/save_checkpoint", json={"path": ""})
    assert failed.status_code == 502 and failed.json()["success"] is False
    assert client.post("/api/command/rm_rf").status_code == 404
    assert client.post("/api/command/stop_learning", headers={"origin": "http://evil.example"}).status_code == 403
    assert commands.calls == [("stop_learning", ""), ("save_checkpoint", "")]


def test_websocket_needs_token_and_own_origin(setup):
    client = setup[0]
    with pytest.raises(WebSocketDisconnect):  # no token
        with client.websocket_connect("/ws", headers={"origin": ORIGIN}):
            pass
    client = authed(client)
    for origin in ["http://evil.example", "http://127.0.0.1:9999", None]:
        headers = {"origin": origin} if origin else {}
        with pytest.raises(WebSocketDisconnect):
            with client.websocket_connect("/ws", headers=headers):
                pass
    with client.websocket_connect("/ws", headers={"origin": "http://localhost:8765"}) as socket:
        assert socket.receive_json()["type"] == "snapshot"


def test_websocket_sends_snapshot_then_events(setup):
    client, files, hub, _, tf, _ = setup
    client = authed(client)
    hub.on_value("loss", 0.5)
    with client.websocket_connect("/ws", headers={"origin": ORIGIN}) as socket:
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
