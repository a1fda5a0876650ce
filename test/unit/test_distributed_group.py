"""tf_node.distributed: a learner group of two processes (gloo on CPU), on this host and across two network
namespaces; the rendezvous refuses a member with another model, naming the key."""
import subprocess
import sys

import pytest
import torch

from tf_node.config import ConfigError, load_config
from tf_node.models.mlp import MLP
from tf_node.ros.master import free_port
from tf_node.bench import netns
from tf_node.testing.group_member import member_row

HIDDEN = [8, 8]


def members(tmp_path, hiddens, prefix=lambda rank: [], addr=lambda rank: "127.0.0.1", env=lambda rank: None):
    """Run one group member per entry of ``hiddens`` (rank i with seed 10 + i); returns what each wrote."""
    port = free_port()
    outs = [str(tmp_path / f"rank{rank}.pt") for rank in range(len(hiddens))]
    processes = [subprocess.Popen([*prefix(rank), sys.executable, "-m", "tf_node.testing.group_member", str(rank),
                                   str(len(hiddens)), addr(rank), str(port), ",".join(map(str, hidden)),
                                   str(10 + rank), outs[rank]],
                                  env=env(rank), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                 for rank, hidden in enumerate(hiddens)]
    for process in processes:
        output, _ = process.communicate(timeout=120)
        assert process.returncode == 0, output
    return [torch.load(out, weights_only=True) for out in outs]


def reference_states(updates=3):
    """What the group must compute: rank 0's network, Adam on the mean of both members' gradients."""
    torch.manual_seed(10)  # rank 0's seed
    model = MLP([[2]], [2], HIDDEN)
    optimizer = torch.optim.Adam(model.parameters(), lr=0.01)
    rows = [member_row(rank) for rank in range(2)]
    states = [{k: v.clone() for k, v in model.state_dict().items()}]
    for _ in range(updates):
        optimizer.zero_grad()
        grads = []
        for x, y in rows:
            model.zero_grad()
            torch.nn.functional.mse_loss(model(x.expand(5, 2)), y.expand(5, 2)).backward()
            grads.append([p.grad.clone() for p in model.parameters()])
        for p, g0, g1 in zip(model.parameters(), *grads):
            p.grad = (g0 + g1) / 2
        optimizer.step()
        states.append({k: v.clone() for k, v in model.state_dict().items()})
    return states


def check_same_steps(results):
    expected = reference_states()
    for rank, result in enumerate(results):
        assert "states" in result, result
        for step, (state, want) in enumerate(zip(result["states"], expected)):
            for key in want:
                torch.testing.assert_close(state[key], want[key], atol=1e-6, rtol=1e-5,
                                           msg=f"rank {rank}, update {step}, {key}")


def test_two_members_start_from_rank_0_and_take_the_averaged_step(tmp_path):
    check_same_steps(members(tmp_path, [HIDDEN, HIDDEN]))


def test_a_member_with_another_model_is_refused_at_the_rendezvous_naming_the_key(tmp_path):
    results = members(tmp_path, [HIDDEN, [8, 9]])
    for result in results:  # both sides learn why; nobody waits for a member that will never step
        assert "model.hidden" in result["refused"] and "rank 1" in result["refused"], result


def test_group_config_is_checked_and_the_shared_keys_are_collected():
    config = load_config({"learners": {"group": {"world_size": 2, "rank": 1, "master_addr": "10.0.0.1"}},
                          "model": {"hidden": [16, 16]}})
    assert config.learners.group.agreed["model.hidden"] == [16, 16]
    assert "learners.learning_rate" in config.learners.group.agreed and "seed" not in config.learners.group.agreed
    with pytest.raises(ConfigError, match="master_addr"):
        load_config({"learners": {"group": {"world_size": 2}}})
    with pytest.raises(ConfigError, match="learners.count"):
        load_config({"learners": {"count": 2, "group": {"world_size": 2, "master_addr": "h"}}})


@pytest.mark.skipif(bool(netns.unavailable()), reason=netns.unavailable() or "namespaces available")
def test_two_members_across_network_namespaces_with_gloo_socket_ifname(tmp_path):
    with netns.NetnsHosts(2, str(tmp_path / "hosts")) as hosts:
        results = members(tmp_path, [HIDDEN, HIDDEN], prefix=lambda rank: ["ip", "netns", "exec", hosts.names[rank]],
                          addr=lambda rank: hosts.addresses[0], env=lambda rank: hosts.env(rank))
    check_same_steps(results)
