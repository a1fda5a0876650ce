"""Models tf_node can build from its config: the built-in ones by name, a user's by import path."""
from __future__ import annotations

import importlib
from typing import Dict

import torch
from torch import nn

from tf_node.config import ConfigError, ModelConfig

BUILT_IN: Dict[str, str] = {
    "mlp": "tf_node.models.mlp:MLP",
    "reach_cnn": "tf_node.models.reach_cnn:ReachCNN",
}


def model_class(kind: str) -> type:
    """The class named by ``model.kind``: a built-in name or ``package.module:ClassName``."""
    path = BUILT_IN.get(kind, kind)
    if ":" not in path:
        raise ConfigError(f"model.kind: {kind!r} is neither a built-in ({', '.join(BUILT_IN)}) "
                          f"nor of the form 'package.module:ClassName'")
    module_name, _, class_name = path.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ConfigError(f"model.kind: cannot import module {module_name!r}: {error}") from error
    try:
        cls = getattr(module, class_name)
    except AttributeError:
        raise ConfigError(f"model.kind: module {module_name!r} has no class {class_name!r}") from None
    if not (isinstance(cls, type) and issubclass(cls, nn.Module)):
        raise ConfigError(f"model.kind: {path!r} is not a torch.nn.Module subclass")
    return cls


def build_model(config: ModelConfig, seed: int) -> nn.Module:
    """A freshly initialised model (seeded), on the configured device, with a dry-run check of its shapes."""
    cls = model_class(config.kind)
    kwargs = dict(config.kwargs)
    if config.kind == "mlp":
        kwargs.setdefault("hidden", config.hidden)
        kwargs.setdefault("activation", config.activation)
    torch.manual_seed(seed)
    try:
        model = cls(config.input_shapes, config.output_shape, **kwargs)
    except TypeError as error:
        raise ConfigError(f"model: cannot construct {config.kind} with kwargs {sorted(kwargs)}: {error}") from error
    try:
        device = torch.device(config.device)
        model = model.to(device)
    except (RuntimeError, AssertionError) as error:
        raise ConfigError(f"model.device: {config.device!r} is not usable here: {error}") from error
    with torch.no_grad():
        probe = [torch.zeros(1, *shape, device=device) for shape in config.input_shapes]
        output = model(*probe)
    if tuple(output.shape[1:]) != tuple(config.output_shape):
        raise ConfigError(f"model.output_shape: the model returns {tuple(output.shape[1:])}, "
                          f"the config says {tuple(config.output_shape)}")
    return model


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
