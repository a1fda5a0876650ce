"""The stacked critics (issue #29) against two separate critics: the same values and gradients given the same
weights, the same networks from a seed as before they were stacked, the separate critics' state_dict layout
both ways, an optimizer state saved over separate critics converted on load, and the policy losses through
detached critic weights giving the policy the gradient it had."""
import copy
import pickle

import pytest
import torch
import torch.nn.functional as F

from tf_node.algorithms.sac import SAC
from tf_node.algorithms.td3 import TD3, Critic, StackedCritics
from tf_node.config import LearnerConfig
from tf_node.models.mlp import MLP

SHAPES = [[3], [2, 2]]  # two observation inputs, one of them 2-D: the concatenation flattens them
ACTION = 2


def _separate(stacked: StackedCritics):
    """Two Critic modules holding the stacked critics' weights."""
    critics = [Critic(SHAPES, ACTION, [16, 8], stacked.activation) for _ in range(2)]
    for i, critic in enumerate(critics):
        view = stacked.view(i)
        with torch.no_grad():
            for layer, piece in zip([m for m in critic.net.layers if isinstance(m, torch.nn.Linear)],
                                    view.net.layers[::2]):
                layer.weight.copy_(piece.weight)
                layer.bias.copy_(piece.bias)
    return critics


def _batch(n=32, seed=0):
    generator = torch.Generator().manual_seed(seed)
    return [torch.randn(n, 3, generator=generator), torch.randn(n, 2, 2, generator=generator)], \
        torch.rand(n, ACTION, generator=generator) * 2 - 1, torch.randn(n, 1, generator=generator)


@pytest.mark.parametrize("activation", ["relu", "tanh"])
def test_stacked_critics_equal_two_separate_critics(activation):
    torch.manual_seed(0)
    stacked = StackedCritics(SHAPES, ACTION, [16, 8], activation)
    separate = _separate(stacked)
    obs, action, target = _batch()
    action = action.requires_grad_()
    q = stacked(obs, action)
    assert q.shape == (2, 32, 1)
    for i, critic in enumerate(separate):
        assert torch.allclose(q[i], critic(obs, action), atol=1e-6)
        assert torch.allclose(stacked.single(i, obs, action), critic(obs, action), atol=1e-6)
    # The gradients of the summed MSEs: each critic's own, in the stacked layout.
    F.mse_loss(q, target.expand_as(q), reduction="sum").div(32).backward()
    (F.mse_loss(separate[0](obs, action), target) + F.mse_loss(separate[1](obs, action), target)).backward()
    for k, (weight_name, bias_name) in enumerate(stacked._names):
        linears = [[m for m in c.net.layers if isinstance(m, torch.nn.Linear)][k] for c in separate]
        for i, linear in enumerate(linears):
            assert torch.allclose(stacked.per_critic(weight_name, getattr(stacked, weight_name).grad)[i],
                                  linear.weight.grad, atol=1e-5)
            assert torch.allclose(stacked.per_critic(bias_name, getattr(stacked, bias_name).grad)[i],
                                  linear.bias.grad, atol=1e-5)


def test_a_seed_gives_the_critics_it_gave_as_separate_modules():
    torch.manual_seed(5)
    before = [Critic(SHAPES, ACTION, [16, 8]) for _ in range(2)]  # TwinCritics made these, in this order
    torch.manual_seed(5)
    stacked = StackedCritics(SHAPES, ACTION, [16, 8])
    for i, critic in enumerate(before):
        assert all(torch.equal(a, b) for a, b in
                   zip(critic.state_dict().values(), [t for layer in stacked.view(i).net.layers[::2]
                                                      for t in (layer.weight, layer.bias)]))


def _td3(seed=0, **options):
    torch.manual_seed(seed)
    return TD3(MLP(SHAPES, [ACTION], hidden=[8]), SHAPES, ACTION, critic_hidden=[16, 8], **options)


def test_state_dict_keeps_the_separate_critics_layout_both_ways():
    td3 = _td3()
    state = td3.state_dict()
    keys = [k for k in state if k.startswith("critic")]
    assert keys == [f"critic_{i}{t}.net.layers.{j}.{p}" for t in ("", "_target") for i in (1, 2)
                    for j in (0, 2, 4) for p in ("weight", "bias")]
    assert state["critic_2.net.layers.0.weight"].shape == (16, 3 + 4 + ACTION)
    assert state["critic_1.net.layers.4.bias"].shape == (1,)
    # A state of separate critics (an old checkpoint's "networks") loads into the stacked ones.
    other = _td3(seed=1)
    other.load_state_dict({k: v.clone() for k, v in state.items()})
    assert all(torch.equal(v, other.state_dict()[k]) for k, v in state.items())
    obs, action, _ = _batch()
    assert torch.equal(other.critics(obs, action), td3.critics(obs, action))
    # Pickled (into a learner process), copied and shared, the layout and the values stay.
    for clone in (pickle.loads(pickle.dumps(td3)), copy.deepcopy(td3)):
        assert list(clone.state_dict()) == list(state)
        assert all(torch.equal(v, clone.state_dict()[k]) for k, v in state.items())
    td3.share_memory()
    assert torch.equal(td3.critic_1.net.layers[0].weight, state["critic_1.net.layers.0.weight"])
    # A missing critic tensor is named by load_state_dict.
    broken = dict(state)
    broken.pop("critic_2.net.layers.2.bias")
    with pytest.raises(RuntimeError, match="critic_2.net.layers.2.bias|critics.bias_1"):
        other.load_state_dict(broken)


def test_views_write_into_the_stacked_weights():
    td3 = _td3()
    with torch.no_grad():
        td3.critic_2_target.net.layers[4].weight.fill_(0.0)
        td3.critic_2_target.net.layers[4].bias.fill_(3.0)
    obs, action, _ = _batch()
    assert torch.all(td3.critics_target(obs, action)[1] == 3.0)
    assert torch.all(td3.critic_2_target(obs, action) == 3.0)


def test_an_optimizer_state_of_separate_critics_is_stacked_on_load():
    td3 = _td3()
    separate = []
    for i in range(2):
        critic = Critic(SHAPES, ACTION, [16, 8])
        critic.load_state_dict({k.split(".", 1)[1]: v for k, v in td3.state_dict().items()
                                if k.startswith(f"critic_{i + 1}.")})
        separate.append(critic)
    old = torch.optim.Adam(list(separate[0].parameters()) + list(separate[1].parameters()), lr=1e-2)
    obs, action, target = _batch()
    for _ in range(3):
        old.zero_grad()
        (F.mse_loss(separate[0](obs, action), target) + F.mse_loss(separate[1](obs, action), target)).backward()
        old.step()
    optimizers = td3.make_optimizers(LearnerConfig(learning_rate=1e-2))
    optimizers["critic"].load_state_dict(old.state_dict())
    group = optimizers["critic"].param_groups[0]
    assert group["fused"] is True  # the checkpoint's loop kernel is not taken over
    for j, parameter in enumerate(td3.critics.parameters()):
        name = list(td3.critics._parameters)[j]
        state = optimizers["critic"].state[parameter]
        for i, critic in enumerate(separate):
            moment = old.state[list(critic.parameters())[j]]["exp_avg"]
            assert torch.equal(td3.critics.per_critic(name, state["exp_avg"])[i], moment)
        assert float(state["step"]) == 3.0
    # A state of some other number of parameters (the policy's) still fails, as torch says.
    wrong = torch.optim.Adam(td3.policy.parameters(), lr=1e-2)
    with pytest.raises(ValueError):
        optimizers["critic"].load_state_dict(wrong.state_dict())


@pytest.mark.parametrize("rule", ["td3", "sac"])
def test_policy_loss_through_detached_critics_gives_the_same_policy_gradient(rule):
    torch.manual_seed(2)
    policy = MLP(SHAPES, [ACTION * (2 if rule == "sac" else 1)], hidden=[8])
    algorithm = (TD3 if rule == "td3" else SAC)(policy, SHAPES, ACTION, critic_hidden=[16, 8])
    obs, _, _ = _batch()
    action = torch.tanh(policy(*obs)[:, :ACTION])
    gradients = []
    for detached in (True, False):
        policy.zero_grad()
        algorithm.critics.zero_grad()
        q = algorithm.critics(obs, action, detached=detached)
        (-q.amin(0).mean()).backward(retain_graph=True)
        gradients.append([p.grad.clone() for p in policy.parameters()])
        assert all((p.grad is None) == detached for p in algorithm.critics.parameters())
    assert all(torch.equal(a, b) for a, b in zip(*gradients))
