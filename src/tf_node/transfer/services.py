"""The world's services as a reset transfer function sees them: names resolved in the actor's namespace."""
from __future__ import annotations

from typing import Any


class WorldServices:
    """``world.call("reset_world", Empty)`` or ``world.call("set_model_state", SetModelState, request)``:
    the service ``name`` of this actor's world (relative names resolve in its namespace, as topics do)."""

    def __init__(self, adapter: Any, namespace: str, timeout_s: float = 5.0):
        self.adapter = adapter
        self.namespace = namespace
        self.timeout_s = timeout_s

    def resolve(self, name: str) -> str:
        return self.adapter.resolve(name, self.namespace)

    def call(self, name: str, srv_type: type, *args: Any, **fields: Any) -> Any:
        """Call the service and return its response; raises if it is not there within ``timeout_s``."""
        return self.adapter.call_service(self.resolve(name), srv_type, args, fields, self.timeout_s)
