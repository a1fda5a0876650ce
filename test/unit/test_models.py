"""Models: MLP shapes, build_model by name and by import path, shape checks, seeded construction."""
import pytest
import torch

from tf_node.config import ConfigError, ModelConfig
from tf_node.models import build_model, count_parameters, model_class
from tf_node.models.mlp import MLP


@pytest.mark.parametrize("hidden", [[], [4], [16, 8], [50, 50, 50]])
@pytest.mark.parametrize("input_shapes, output_shape", [([[3]], [2]), ([[2, 3], [4]], [5]), ([[1]], [2, 3])])
def test_mlp_shapes(hidden, input_shapes, output_shape):
    model = MLP(input_shapes, output_shape, hidden=hidden)
    inputs = [torch.randn(7, *shape) for shape in input_shapes]
    assert tuple(model(*inputs).shape) == (7, *output_shape)
    linears = [m for m in model.modules() if isinstance(m, torch.nn.Linear)]
    assert [m.out_features for m in linears[:-1]] == hidden
    assert linears[0].in_features == sum(int(torch.tensor(s).prod()) for s in input_shapes)


def test_mlp_parameter_count_matches_a_plain_computation():
    model = MLP([[3]], [2], hidden=[5, 4])
    assert count_parameters(model) == (3 * 5 + 5) + (5 * 4 + 4) + (4 * 2 + 2)


@pytest.mark.parametrize("activation", ["relu", "tanh", "elu", "sigmoid"])
def test_mlp_activations(activation):
    assert tuple(MLP([[2]], [1], hidden=[3], activation=activation)(torch.zeros(1, 2)).shape) == (1, 1)


@pytest.mark.parametrize("activation", ["relu", "tanh", "elu", "sigmoid"])
@pytest.mark.parametrize("hidden, input_shapes", [([], [[3]]), ([50, 50, 50], [[3]]), ([8, 4], [[2, 3], [4]])])
def test_mlp_single_sample_inference_matches_the_batch_path(activation, hidden, input_shapes):
    # The actor's step (one sample, no gradients) takes a matrix-vector path; it must compute the same.
    torch.manual_seed(0)
    model = MLP(input_shapes, [2, 3], hidden=hidden, activation=activation)
    batch = [torch.randn(4, *shape) for shape in input_shapes]
    with torch.inference_mode():
        expected = model(*batch)
        singles = torch.cat([model(*[x[i:i + 1] for x in batch]) for i in range(4)])
    assert singles.shape == expected.shape == (4, 2, 3)
    torch.testing.assert_close(singles, expected)
    with torch.no_grad():
        # parameters re-pointed (as an actor's flat buffer does) or replaced are the ones used
        model.layers[0].weight.data = model.layers[0].weight.data * 2
        model.layers[-1].bias = torch.nn.Parameter(model.layers[-1].bias + 1)
        torch.testing.assert_close(model(*[x[:1] for x in batch]), model(*batch)[:1])
    one = [x[:1].requires_grad_() for x in batch]
    model(*one).sum().backward()  # with gradients: the batch path, differentiable
    assert one[0].grad is not None


def test_mlp_unknown_activation():
    with pytest.raises(ValueError, match="swish"):
        MLP([[2]], [1], activation="swish")


def test_build_model_built_in_uses_hidden_and_activation():
    model = build_model(ModelConfig(input_shapes=[[3]], output_shape=[2], hidden=[6, 7], activation="tanh"), 0)
    assert isinstance(model, MLP)
    assert [m.out_features for m in model.modules() if isinstance(m, torch.nn.Linear)] == [6, 7, 2]
    assert any(isinstance(m, torch.nn.Tanh) for m in model.modules())


def test_build_model_user_class_by_import_path():
    config = ModelConfig(kind="tf_node.models.mlp:MLP", input_shapes=[[4]], output_shape=[3],
                         kwargs={"hidden": [8]})
    model = build_model(config, 0)
    assert isinstance(model, MLP)
    assert tuple(model(torch.zeros(2, 4)).shape) == (2, 3)
    assert [m.out_features for m in model.modules() if isinstance(m, torch.nn.Linear)] == [8, 3]


@pytest.mark.parametrize("kind, message", [
    ("no_such_model", "neither a built-in"),
    ("tf_node.no_such_module:MLP", "cannot import module 'tf_node.no_such_module'"),
    ("tf_node.models.mlp:Nope", "has no class 'Nope'"),
    ("tf_node.models.mlp:ACTIVATIONS", "not a torch.nn.Module subclass"),
    ("tf_node.config:ModelConfig", "not a torch.nn.Module subclass"),
])
def test_bad_model_path_errors(kind, message):
    with pytest.raises(ConfigError, match="model.kind") as info:
        model_class(kind)
    assert message in str(info.value)
    with pytest.raises(ConfigError):
        build_model(ModelConfig(kind=kind), 0)


def test_bad_kwargs_error_names_the_model():
    with pytest.raises(ConfigError, match="cannot construct"):
        build_model(ModelConfig(kwargs={"widths": [3]}), 0)


class _WrongOutput(torch.nn.Module):
    def __init__(self, input_shapes, output_shape):
        super().__init__()
        self.linear = torch.nn.Linear(input_shapes[0][0], output_shape[0] + 1)

    def forward(self, x):
        return self.linear(x)


def test_output_shape_mismatch_error():
    config = ModelConfig(kind=f"{__name__}:_WrongOutput", input_shapes=[[3]], output_shape=[2])
    with pytest.raises(ConfigError, match="model.output_shape") as info:
        build_model(config, 0)
    assert "(3,)" in str(info.value) and "(2,)" in str(info.value)


def test_seeded_construction_is_deterministic():
    config = ModelConfig(input_shapes=[[3]], output_shape=[2], hidden=[10, 10])
    first, second, other = build_model(config, 5), build_model(config, 5), build_model(config, 6)
    for a, b in zip(first.state_dict().values(), second.state_dict().values()):
        assert torch.equal(a, b)
    assert any(not torch.equal(a, c) for a, c in zip(first.state_dict().values(), other.state_dict().values()))


@pytest.mark.parametrize("activation", ["relu", "elu"])
@pytest.mark.parametrize("input_shapes", [[[3]], [[2, 3]], [[2], [4]]])
def test_forward_sample_equals_a_batch_of_one(activation, input_shapes):
    # The actor's call (and the benchmark's forward floor): the MLP's forward_one, else a batch of one.
    from tf_node.core.actor import forward_sample

    torch.manual_seed(1)
    model = MLP(input_shapes, [3], hidden=[16, 16], activation=activation)
    sample = [torch.randn(*shape) for shape in input_shapes]
    expected = model(*[x.unsqueeze(0) for x in sample])[0]
    with torch.inference_mode():
        output = forward_sample(model, sample)
    assert output.shape == (3,)
    torch.testing.assert_close(output, expected.detach())
    plain = torch.nn.Sequential(torch.nn.Flatten(), torch.nn.Linear(3, 3))  # a model without forward_one
    assert forward_sample(plain, [torch.randn(3)]).shape == (3,)
