"""The learning rules: TD3's and SAC's targets against values worked out by hand, terminal and time-limit
transitions, the squashed Gaussian's log-probability against the plain formula, and each rule learning a
1-D task, serial and seeded, within a stated number of updates."""
import math

import pytest
import torch

from tf_node.algorithms import build_algorithm, policy_model_config
from tf_node.algorithms.sac import SAC, SquashedGaussian, gaussian_parameters, squashed_sample
from tf_node.algorithms.td3 import TD3, GaussianNoise, split_transitions, transition_fields
from tf_node.config import LearnerConfig, load_config
from tf_node.core.learner import Learner
from tf_node.core.parameters import ParameterStore
from tf_node.core.replay import ReplayMemory
from tf_node.models import build_model
from tf_node.models.mlp import MLP


def _linear(module: MLP, weight, bias) -> MLP:
    """Set a hidden-less MLP (one Linear layer) to the given weight and bias."""
    layer = module.layers[0]
    with torch.no_grad():
        layer.weight.copy_(torch.tensor(weight, dtype=torch.float32))
        layer.bias.copy_(torch.tensor(bias, dtype=torch.float32))
    return module


def _tiny_td3(**options) -> TD3:
    td3 = TD3(MLP([[1]], [1], hidden=[]), [[1]], 1, critic_hidden=[], gamma=0.9, **options)
    _linear(td3.policy_target, [[0.5]], [0.0])                  # a' = tanh(0.5 s')
    _linear(td3.critic_1_target.net, [[1.0, 2.0]], [0.5])       # Q1'(s, a) = s + 2a + 0.5
    _linear(td3.critic_2_target.net, [[3.0, 0.0]], [0.0])       # Q2'(s, a) = 3s
    return td3


def test_td3_target_by_hand_terminal_and_time_limit():
    td3 = _tiny_td3(target_noise=0.0)
    next_obs = [torch.tensor([[1.0], [1.0], [-2.0]])]
    reward = torch.tensor([[1.0], [1.0], [0.0]])
    terminal = torch.tensor([[0.0], [1.0], [0.0]])  # a time limit is not terminal: it bootstraps
    target = td3.critic_target(reward, next_obs, terminal, torch.Generator().manual_seed(0))
    # s' = 1: a' = tanh(0.5) = 0.46211716, Q1' = 1 + 0.92423431 + 0.5 = 2.42423431, Q2' = 3; the min is Q1'.
    # s' = -2: a' = tanh(-1) = -0.76159416, Q1' = -2 - 1.52318831 + 0.5 = -3.02318831, Q2' = -6: min is Q2'.
    expected = [1.0 + 0.9 * 2.42423431, 1.0, 0.0 + 0.9 * -6.0]
    assert target.flatten().tolist() == pytest.approx(expected, abs=1e-6)


def test_td3_target_smoothing_noise_is_clipped():
    td3 = _tiny_td3(target_noise=100.0, target_noise_clip=0.1)
    next_obs = [torch.zeros(256, 1)]
    target = td3.critic_target(torch.zeros(256, 1), next_obs, torch.zeros(256, 1), torch.Generator().manual_seed(1))
    # a' = clip(0 + noise, -0.1, 0.1): Q1' = 2a' + 0.5 in [0.3, 0.7] but Q2' = 0 is the min everywhere.
    assert torch.all(target == 0.0)
    td3 = _tiny_td3(target_noise=100.0, target_noise_clip=0.1)
    _linear(td3.critic_2_target.net, [[0.0, 0.0]], [10.0])
    target = td3.critic_target(torch.zeros(256, 1), next_obs, torch.zeros(256, 1), torch.Generator().manual_seed(1))
    values = (target / 0.9 - 0.5) / 2.0  # back to a'
    assert values.min() >= -0.1 - 1e-6 and values.max() <= 0.1 + 1e-6
    assert sorted({round(v, 4) for v in values.flatten().tolist()}) == [-0.1, 0.1]  # the noise saturates


def test_td3_delays_the_policy_and_the_targets():
    td3 = TD3(MLP([[1]], [1], hidden=[8]), [[1]], 1, critic_hidden=[8], policy_delay=2)
    optimizers = td3.make_optimizers(LearnerConfig(learning_rate=1e-2))
    columns = [torch.randn(16, 1), torch.rand(16, 1) * 2 - 1, torch.randn(16, 1), torch.randn(16, 1), torch.zeros(16, 1)]
    policy, target = [p.clone() for p in td3.policy.parameters()], [p.clone() for p in td3.policy_target.parameters()]
    td3.update(columns, optimizers, 1, torch.Generator().manual_seed(0))
    assert all(torch.equal(a, b) for a, b in zip(policy, td3.policy.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(target, td3.policy_target.parameters()))
    td3.update(columns, optimizers, 2, torch.Generator().manual_seed(0))
    assert not all(torch.equal(a, b) for a, b in zip(policy, td3.policy.parameters()))
    assert not all(torch.equal(a, b) for a, b in zip(target, td3.policy_target.parameters()))


def test_squashed_sample_log_probability_matches_the_plain_formula():
    generator = torch.Generator().manual_seed(3)
    mean, log_std = torch.randn(64, 2, generator=generator) * 2, torch.randn(64, 2, generator=generator) - 1
    noise = torch.randn(64, 2, generator=generator)
    action, log_prob = squashed_sample(mean, log_std, noise)
    u = mean + log_std.exp() * noise
    normal = torch.distributions.Normal(mean.double(), log_std.exp().double())
    plain = (normal.log_prob(u.double()) - torch.log(1 - torch.tanh(u.double()) ** 2)).sum(-1, keepdim=True)
    assert torch.allclose(action, torch.tanh(u))
    assert torch.allclose(log_prob.double(), plain, atol=1e-4)


def test_sac_target_by_hand_terminal_and_time_limit():
    sac = SAC(MLP([[1]], [2], hidden=[]), [[1]], 1, critic_hidden=[], gamma=0.9, initial_temperature=0.2)
    _linear(sac.policy, [[0.5], [0.0]], [0.0, math.log(0.5)])   # mean = 0.5 s, std = 0.5
    _linear(sac.critic_1_target.net, [[1.0, 2.0]], [0.5])
    _linear(sac.critic_2_target.net, [[3.0, 0.0]], [0.0])
    next_obs = [torch.tensor([[1.0], [1.0]])]
    reward, terminal = torch.tensor([[1.0], [1.0]]), torch.tensor([[0.0], [1.0]])
    alpha = torch.tensor([0.2])
    target = sac.critic_target(reward, next_obs, terminal, alpha, torch.Generator().manual_seed(7))
    # The same draw by hand: a' = tanh(0.5 + 0.5 n), log pi = log N(n) - log 0.5 - log(1 - a'^2).
    n = torch.randn((2, 1), generator=torch.Generator().manual_seed(7))[0, 0].item()
    a = math.tanh(0.5 + 0.5 * n)
    log_pi = -0.5 * n * n - 0.5 * math.log(2 * math.pi) - math.log(0.5) - math.log(1 - a * a)
    soft_q = min(1.0 + 2 * a + 0.5, 3.0) - 0.2 * log_pi
    assert target[0, 0].item() == pytest.approx(1.0 + 0.9 * soft_q, abs=1e-4)
    assert target[1, 0].item() == pytest.approx(1.0, abs=1e-6)  # terminal: the reward alone


def test_sac_learns_its_temperature_toward_the_target_entropy():
    sac = SAC(MLP([[1]], [2], hidden=[16]), [[1]], 1, critic_hidden=[16])
    optimizers = sac.make_optimizers(LearnerConfig(learning_rate=1e-2))
    assert set(optimizers) == {"policy", "critic", "temperature"}
    before = sac.temperature
    columns = [torch.randn(32, 1), torch.rand(32, 1) * 2 - 1, torch.randn(32, 1), torch.randn(32, 1), torch.zeros(32, 1)]
    for i in range(20):
        assert sac.update(columns, optimizers, i + 1, torch.Generator().manual_seed(i)) is not None
    assert sac.temperature != before


def test_selectors_explore_and_evaluate_deterministically():
    generator = torch.Generator().manual_seed(0)
    output = torch.tensor([0.3, -0.2])
    assert torch.equal(GaussianNoise().select(output, 0.0, generator), torch.tanh(output))
    assert not torch.equal(GaussianNoise().select(output, 0.5, generator), torch.tanh(output))
    sac_output = torch.tensor([0.3, -0.2, -1.0, 0.0])
    assert torch.equal(SquashedGaussian().select(sac_output, 0.0, generator), torch.tanh(sac_output[:2]))
    mean, log_std = gaussian_parameters(torch.tensor([0.0, 50.0]))
    assert log_std.item() == 2.0  # clamped as SB3 does


def test_non_finite_batch_changes_nothing():
    td3 = TD3(MLP([[1]], [1], hidden=[8]), [[1]], 1, critic_hidden=[8])
    optimizers = td3.make_optimizers(LearnerConfig())
    before = {k: v.clone() for k, v in td3.state_dict().items()}
    columns = [torch.randn(8, 1), torch.zeros(8, 1), torch.full((8, 1), math.nan), torch.randn(8, 1), torch.zeros(8, 1)]
    assert td3.update(columns, optimizers, 2, torch.Generator()) is None
    assert all(torch.equal(before[k], v) for k, v in td3.state_dict().items())


def test_transition_fields_and_split_agree():
    fields = transition_fields([[3], [2]], 4)
    assert [name for name, _ in fields] == ["obs_0", "obs_1", "action", "reward", "next_obs_0", "next_obs_1", "terminal"]
    columns = [torch.full((5, *shape), float(i)) for i, (_, shape) in enumerate(fields)]
    obs, action, reward, next_obs, terminal = split_transitions(columns, 2)
    assert [o[0, 0].item() for o in obs] == [0, 1] and action[0, 0] == 2 and reward[0, 0] == 3
    assert [o[0, 0].item() for o in next_obs] == [4, 5] and terminal[0, 0] == 6


# -- learning a 1-D task ------------------------------------------------------------------------------------
UPDATES = {"td3": 1500, "ddpg": 1500, "sac": 1500}
"""Updates each rule gets to learn the task below (about 3 s each here)."""


@pytest.mark.parametrize("name", ["td3", "ddpg", "sac"])
def test_rule_learns_a_one_step_task_serial_and_seeded(name):
    """Observation x in [-1, 1]; the reward -(a - 0.8 x)^2 of a one-step (terminal) episode; the best action
    is 0.8 x. Filled with uniform random actions, the replay teaches the policy within UPDATES[name]."""
    config = load_config({"seed": 4, "algorithm": {"name": name, "critic_hidden": [32, 32]},
                          "model": {"input_shapes": [[1]], "output_shape": [1], "hidden": [32, 32]},
                          "learners": {"batch_size": 64, "learning_rate": 3e-3}, "replay": {"min_size": 1}})
    results = []
    for _ in range(2):  # twice: the same seed gives the same policy
        algorithm = build_algorithm(config, build_model(policy_model_config(config), config.seed))
        generator = torch.Generator().manual_seed(config.seed)
        replay = ReplayMemory.with_fields(algorithm.replay_fields(), capacity=4000)
        x = torch.rand(4000, 1, generator=generator) * 2 - 1
        a = torch.rand(4000, 1, generator=generator) * 2 - 1
        for i in range(4000):
            replay.add_row((x[i], a[i], -(a[i] - 0.8 * x[i]) ** 2, x[i], torch.ones(1)))
        learner = Learner(0, algorithm, replay, ParameterStore(algorithm.policy), config.learners, config.seed)
        for _ in range(UPDATES[name]):
            learner.step()
        probe = torch.linspace(-1, 1, 41).unsqueeze(1)
        with torch.no_grad():
            output = algorithm.policy(probe)
        act = algorithm.selector().select(output, 0.0, generator)
        results.append(act)
    error = (results[0] - 0.8 * probe).abs().mean().item()
    assert error < 0.1, f"{name}: mean |a - 0.8 x| = {error:.3f} after {UPDATES[name]} updates"
    assert torch.equal(results[0], results[1])
