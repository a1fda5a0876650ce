"""Typed configuration of the web node (its private parameters, ``launch/web.launch``)."""
from __future__ import annotations

import dataclasses
from typing import Any, List, Mapping

from tf_node.typed_config import ConfigError, from_mapping


@dataclasses.dataclass
class WebConfig:
    node: str = "/tf_node"
    """The tf_node this page shows and steers (its resolved name: services, topics and ``transfer.files``)."""
    world: str = ""
    """Namespace of the bullet_sim node whose ``pause_physics``, ``unpause_physics`` and ``reset_world`` the
    buttons call (``/husky`` in the VDP study); empty hides the world controls."""
    host: str = "127.0.0.1"
    """Address to bind. The page can change code the node runs: anything but loopback exposes that."""
    port: int = 8765
    token: str = ""
    """The secret every request and the websocket must carry; empty = a fresh random one per start. Its URL
    is printed on the terminal (stdout, when it is one) and written to a 0600 file, never to the ROS logs
    (as Jupyter does)."""
    allowed_origins: List[str] = dataclasses.field(default_factory=list)
    """Extra websocket Origins to accept besides http://host:port, http://127.0.0.1:port, http://localhost:port,
    http://[::1]:port (e.g. an ssh tunnel's local port: ``http://localhost:9000``); their hosts are allowed as
    ``Host`` too."""
    allowed_hosts: List[str] = dataclasses.field(default_factory=list)
    """Extra ``Host`` headers to answer (``name:port``) besides 127.0.0.1, localhost and [::1] at ``port``, the
    bound host and the hosts of ``allowed_origins``; any other Host is refused (403: DNS rebinding)."""
    camera_topic: str = ""
    """sensor_msgs/Image (rgb8) shown live, e.g. ``/camera/image_raw`` of the UR10 world; empty = none."""
    odom_topic: str = ""
    """nav_msgs/Odometry whose path is drawn from above, e.g. ``/husky/odom``; empty = no top view."""
    limit_cycle_mu: float = 0.0
    """Draw the Van der Pol limit cycle of this damping in the top view (the VDP study: 1.0); 0 = none."""
    log_nodes: List[str] = dataclasses.field(default_factory=list)
    """Nodes whose rosout lines the log shows; empty = ``node`` only."""
    max_points: int = 600
    """Points kept per plot (at tf_node's 2 Hz stats rate: 5 minutes)."""
    push_period_s: float = 0.25
    """How often the websocket sends what changed: markers show within this plus the node's watch period."""
    max_file_bytes: int = 1_000_000
    """Largest TF file the page saves (a bigger body is refused with 413)."""


def load_web_config(values: Mapping[str, Any]) -> WebConfig:
    """Build and check a :class:`WebConfig`; a bad key or value raises ConfigError naming it."""
    config = from_mapping(WebConfig, dict(values))
    if not 1 <= config.port <= 65535:  # a fixed port: the websocket's Origin check names it
        raise ConfigError(f"port: 1-65535, got {config.port}")
    if config.push_period_s <= 0 or config.max_points < 2:
        raise ConfigError("push_period_s must be > 0 and max_points >= 2")
    if not config.node.startswith("/"):
        raise ConfigError(f"node: a resolved name (starting with /), got {config.node!r}")
    return config
