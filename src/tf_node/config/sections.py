"""Every key of tf_node's YAML config, section by section: one typed dataclass per section, a docstring per
field. This file is the reference for the config keys; :mod:`tf_node.config.checks` holds the checks across
them and :mod:`tf_node.config` loads a file into :class:`NodeConfig`.
"""
from __future__ import annotations

import dataclasses
import os
from typing import Any, Dict, List, Union

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
TRANSFER_DIR = os.path.join(PACKAGE_DIR, "transfer_functions")


def transfer_file_candidates(path: str, config_dir: str) -> List[str]:
    """Where a TF file named in ``transfer.files`` may be, in order: absolute, relative to the config file's
    directory, in the package's transfer_functions/. Here (not in composition.py) so that the web node resolves
    the same files without importing torch."""
    if os.path.isabs(path):
        return [path]
    return [os.path.normpath(os.path.join(config_dir or os.getcwd(), os.path.expanduser(path))),
            os.path.join(TRANSFER_DIR, path)]


@dataclasses.dataclass
class ModelConfig:
    kind: str = "mlp"
    """``mlp`` (the built-in :class:`tf_node.models.mlp.MLP`), ``reach_cnn``, or a user class as
    ``package.module:ClassName``, constructed as ``Class(input_shapes, output_shape, **kwargs)``."""
    input_shapes: List[List[int]] = dataclasses.field(default_factory=lambda: [[2]])
    """Shape of each model input without the batch dimension, in the order the world-state TF returns them."""
    output_shape: List[int] = dataclasses.field(default_factory=lambda: [2])
    """Shape of the model output (and of the supervising target) without the batch dimension."""
    hidden: List[int] = dataclasses.field(default_factory=lambda: [50, 50, 50])
    """Hidden layer widths of the MLP (the thesis's VDP network: three layers of 50)."""
    activation: str = "relu"
    """Hidden activation of the MLP: relu, tanh, elu or sigmoid; the output layer is linear."""
    kwargs: Dict[str, Any] = dataclasses.field(default_factory=dict)
    """Extra keyword arguments for the model class."""
    device: str = "cpu"
    """Torch device of the actors' and learners' model copies: ``cpu`` or ``cuda`` (``cuda:N``)."""
    threads: int = 1
    """torch intra-op threads per process; 1 keeps the actor's latency flat on a small machine."""


@dataclasses.dataclass
class AlgorithmConfig:
    name: str = "supervised"
    """The learning rule: ``supervised`` (the model learns the ``@supervisor`` signal; the thesis's rule),
    ``td3``, ``ddpg`` (TD3 without policy delay and target smoothing) or ``sac``, which learn from the
    ``@reward`` and ``@episode_end`` transfer functions. With an RL rule, ``model`` describes the policy:
    ``input_shapes`` the observation, ``output_shape`` the action (SAC's policy outputs twice that: mean and
    log standard deviation, which tf_node sets up itself)."""
    action_low: List[float] = dataclasses.field(default_factory=list)
    """RL: the action's lower bounds, one per dimension (empty = -1 each). The policy acts in [-1, 1], scaled
    to the bounds before the ``@action`` TF sees it; the replay memory keeps the [-1, 1] action."""
    action_high: List[float] = dataclasses.field(default_factory=list)
    """RL: the action's upper bounds (empty = +1 each)."""
    gamma: float = 0.99
    """RL: discount factor."""
    tau: float = 0.005
    """RL: Polyak averaging rate of the target networks."""
    critic_hidden: List[int] = dataclasses.field(default_factory=lambda: [256, 256])
    """RL: hidden widths of each critic (an MLP over the flattened observation and the action)."""
    critic_learning_rate: float = 0.0
    """RL: the critics' step size; 0 = ``learners.learning_rate``."""
    policy_delay: int = 2
    """TD3: one policy and target update every this many critic updates (DDPG: 1)."""
    target_noise: float = 0.2
    """TD3: standard deviation of the target policy smoothing noise (DDPG: 0)."""
    target_noise_clip: float = 0.5
    """TD3: the smoothing noise is clipped to +- this."""
    initial_temperature: float = 1.0
    """SAC: the entropy temperature alpha at the start (SB3's ``ent_coef='auto'`` starts at 1.0)."""
    learn_temperature: bool = True
    """SAC: learn alpha toward ``target_entropy``; false keeps ``initial_temperature``."""
    target_entropy_per_dim: float = -1.0
    """SAC: target entropy per action dimension (SB3's default: -1, so -action_dim in total)."""


@dataclasses.dataclass
class LearnerGroupConfig:
    """Learner hosts in one torch.distributed data-parallel group (:mod:`tf_node.distributed`,
    docs/distributed.md): each host's learner all-reduces its gradients with the others' before every step."""
    world_size: int = 1
    """Learner hosts in the group (one learner process each); 1 = no group."""
    rank: int = 0
    """This host's place in the group; rank 0 hosts the rendezvous and its parameters are everyone's start."""
    master_addr: str = ""
    """Rank 0's address (its TCPStore listens there)."""
    master_port: int = 29500
    """The rendezvous port on rank 0."""
    backend: str = "gloo"
    """``gloo`` (CPU) or ``nccl`` (GPUs). gloo binds to what the hostname resolves to unless the environment
    variable GLOO_SOCKET_IFNAME names the interface (no ``^lo`` exclusions there, unlike NCCL's)."""
    timeout_s: float = 120.0
    """How long rank 0 waits for the others at the rendezvous, and each collective for the slowest member."""
    agreed: Dict[str, Any] = dataclasses.field(default_factory=dict)
    """Set by the loader, not by users: the keys every member must share (model, algorithm, the learners'
    hyperparameters), compared at the rendezvous."""


@dataclasses.dataclass
class LearnerConfig:
    count: int = 1
    """Number of learners n; each draws its own mini-batches and updates the shared parameters."""
    mode: str = "process"
    """``process`` (own interpreter, no lock shared with the actors: the default, see README's benchmark),
    ``thread`` (the thesis's design) or ``serial`` (stepped by the actor itself: deterministic, for tests)."""
    optimizer: str = "adam"
    """adam, sgd or rmsprop (torch.optim), each learner with its own optimizer state."""
    learning_rate: float = 1e-3
    """Optimizer step size (the thesis: Adam, 1e-3)."""
    loss: str = "mse"
    """mse, l1 or huber."""
    batch_size: int = 5
    """Mini-batch size drawn from the replay memory (the thesis's VDP: 5)."""
    publish_every: int = 1
    """Publish a new parameter version for the actors every this many updates."""
    max_updates_per_s: float = 0.0
    """Cap on each learner's update rate; 0 = as fast as it can."""
    cpus: List[int] = dataclasses.field(default_factory=list)
    """Process mode: CPU cores the learner processes are pinned to (empty = wherever the OS puts them).
    With ``actors.cpus`` this keeps a learner from evicting the actor's caches and time slices."""
    updates_per_step: int = 1
    """Serial mode only: learner updates run after each actor step."""
    updates_per_sample: float = 0.0
    """Thread and process modes: each learner keeps its updates at most this many per sample inserted into
    the replay memory, divided by the number of learners (0 = as fast as it can). 1.0 with one learner is
    Stable-Baselines3's ``train_freq=1, gradient_steps=1``: one gradient step per environment step."""
    max_update_lag: int = 0
    """RL, with ``updates_per_sample``: an actor waits before acting while the learners are more than this many
    updates behind the ratio (Acme's SampleToInsertRatio rate limiter), at most ``max_wait_s`` per step, so the
    ratio holds from both sides; 0 = actors never wait for learners."""
    max_wait_s: float = 1.0
    """RL: longest an actor waits for the learners in one step (a stopped learner must not stop the actors)."""
    start_learning: bool = True
    """Learning is on when the actors start; ``~stop_learning`` and ``~start_learning`` toggle it."""
    group: LearnerGroupConfig = dataclasses.field(default_factory=LearnerGroupConfig)
    """Learners across hosts (torch.distributed); the default is no group."""
    exit_after_updates: int = 0
    """Batch runs: once the learners have made this many updates (all together), stop learning, write the
    checkpoint (``checkpoint_path``) and exit (status 0); 0 = run until shut down. Learners in threads or
    processes may overshoot by the updates of one poll of the node (50 ms)."""
    max_restarts: int = 5
    """Thread and process modes: a learner that dies (SIGKILL, the OOM killer, an exception out of its loop) is
    started again from the current parameters with the optimizer state of the last checkpoint; one that dies
    this many times within ``restart_window_s`` is reported and left stopped. 0 = never restart."""
    restart_window_s: float = 60.0
    """The window of ``max_restarts``."""
    supervise_period_s: float = 0.1
    """How often the learners are checked for life (a dead one is restarted at the next check)."""


@dataclasses.dataclass
class ReplayConfig:
    capacity: int = 500
    """Most samples held; the oldest is dropped when full (the thesis's VDP: 500)."""
    min_size: int = 250
    """Learning starts once this many samples are stored (the thesis's VDP: 250)."""


@dataclasses.dataclass
class ActorConfig:
    namespaces: List[str] = dataclasses.field(default_factory=lambda: [""])
    """One entry per actor (m = the list's length): relative TF topics resolve inside that namespace,
    so actor i talks to world i. ``""`` means tf_node's own namespace."""
    cpus: List[int] = dataclasses.field(default_factory=list)
    """CPU cores the node's own process (the actors' threads) is pinned to (empty = no pinning)."""
    update_period_steps: int = 1
    """An actor refreshes its parameter snapshot when a new version exists, at most every this many steps."""
    update_period_s: float = 0.0
    """... and at most every this many seconds (0 = no time limit): with a large model, a refresh copies it."""
    pairing_window_s: float = 1.0
    """A supervising signal without a header pairs with the latest world state at most this old."""
    pairing_slop_s: float = 0.0
    """Stamped pairing: world state and supervisor stamps may differ by at most this much."""
    timing_log_size: int = 200000
    """Per-step stage timings kept for ``~timing_log`` (the benchmark reads them)."""
    timing_detail: bool = False
    """Also record each step's context switches (two ``getrusage`` calls, about 1 us a step): the benchmark
    uses them to tell why a step took long (preempted by another task, or blocked waiting)."""
    exploration: List[float] = dataclasses.field(default_factory=list)
    """RL: each actor's exploration scale, one per namespace (Ape-X gives each actor its own): TD3's and
    DDPG's Gaussian noise standard deviation in the [-1, 1] action space, SAC's multiplier of the policy's
    own standard deviation. Empty = 0.1 for TD3/DDPG and 1.0 for SAC, for every actor."""
    realtime_priority: int = 0
    """SCHED_FIFO priority (1-99) for the threads that run actor steps; 0 = the normal class. It keeps other
    tasks from taking the actor's core mid-step (issue 6: the largest steps). Needs CAP_SYS_NICE or an rtprio
    limit (``ulimit -r``); refused, it is logged once and the steps run at the normal class. Meant for
    process learners: a thread learner shares the actors' cores and gets what a FIFO actor leaves it (the
    benchmark: 13 % of the bare loop, 27 % at the normal class)."""


@dataclasses.dataclass
class OfflineConfig:
    enabled: bool = False
    """Run the offline training stage before the actors start."""
    dataset: Union[str, List[str]] = ""
    """``.npz`` file with arrays ``input_0`` (``input_1``...) and ``target``, or recordings: a ``.bag``, a folder
    of bags or a list of bags, read through this node's transfer functions (section ``bags``); relative to
    the config file. With an RL rule: an ``.npz`` of transitions, arrays ``obs_0``.., ``action`` (in [-1, 1]),
    ``reward``, ``next_obs_0``.., ``terminal`` (a checkpoint's replay as it stores them), or bags, read into
    transitions through the world-state, reward, episode and ``@recorded_action`` TFs; test sets and test-loss
    stop conditions do not apply then."""
    test_dataset: Union[str, List[str]] = ""
    """Optional separate test set (``.npz`` or bags, as ``dataset``); otherwise ``test_fraction`` is split off."""
    test_fraction: float = 0.3
    """Share of ``dataset`` held out for testing when no ``test_dataset`` is given."""
    test_batch: int = 100
    """Test samples drawn at random for each logged evaluation (the thesis: 100)."""
    batch_size: int = 5
    """Mini-batch size of offline updates."""
    max_epochs: float = 10.0
    """Stop after this many passes over the training data (fractions allowed)."""
    max_updates: int = 0
    """Stop after this many updates in total (0 = no limit)."""
    max_seconds: float = 0.0
    """Stop after this much wall time (0 = no limit)."""
    loss_threshold: float = 0.0
    """Stop once the test loss falls below this (0 = never)."""
    early_stopping_patience: int = 0
    """Stop when the test loss has not improved for this many evaluations (0 = off); the best parameters
    are restored."""
    eval_every: int = 100
    """Evaluate (and log a CSV row) every this many updates."""
    log_csv: str = ""
    """CSV of update, epoch, seconds, train_loss, test_loss, relative to the config file's folder (as every path
    here: ``checkpoint_path``); empty = no file."""
    exit_when_done: bool = False
    """Batch runs: when the offline stage has stopped, write the checkpoint (``checkpoint_path``) and exit
    (status 0) instead of starting the actors and learners, so a script can wait for the process to end."""


@dataclasses.dataclass
class EvaluationConfig:
    dataset: Union[str, List[str]] = ""
    """Test set (``.npz`` or bags, as ``offline.dataset``) evaluated while learning online; empty = off."""
    every_updates: int = 100
    """Evaluate after every this many updates of learner 0."""
    batch: int = 100
    """Test samples drawn at random per evaluation (the thesis: 100)."""
    log_csv: str = ""
    """CSV of update, seconds, test_loss for the online stage, relative to the config file's folder; empty = no
    file."""


@dataclasses.dataclass
class EpisodeConfig:
    max_steps: int = 0
    """RL: an episode reaching this many actor steps ends as a time limit (it bootstraps), ``time_limit()``, so
    with ``success=False``; checked after the ``@episode_end`` TF, whose own end at that step wins (a task whose
    time-out is a success returns ``time_limit(success=True)`` there); 0 = only the ``@episode_end`` TF ends
    episodes."""
    random_steps: int = -1
    """RL: actions are drawn uniformly from the bounds until the replay memory holds this many transitions
    (SB3's ``learning_starts``); -1 = ``replay.min_size``."""
    max_env_steps: int = 0
    """RL: after this many environment steps (all actors) the node writes its checkpoint and exits, for batch
    runs such as ``make rl``; 0 = run until stopped."""
    eval_every_steps: int = 0
    """RL: every this many environment steps (all actors together), actor 0 runs ``eval_episodes``
    evaluation episodes without exploration, whose transitions are not stored, from its next episode boundary
    on; the point is at the env steps and learner updates of that start. An evaluation that lasts past two or
    more further multiples (the other actors train on) is the only point for them, and the log says so
    (tf_node.core.rl_actor.Schedule); 0 = no evaluation."""
    eval_episodes: int = 10
    """RL: episodes per evaluation; episode ``i`` of each evaluation has ``episode.eval_index == i``, so the
    reset TF can set up the same held-out goal each time."""
    log_csv: str = ""
    """RL: CSV of every finished episode (actor, evaluation flag, steps, return, success), relative to the config
    file's folder (as every path here: ``checkpoint_path``), written anew at each start; empty = none."""
    eval_csv: str = ""
    """RL: CSV of each evaluation (env steps and learner updates at its start, success rate, mean return), relative
    to the config file's folder, written anew at each start; empty = none."""
    tensorboard_dir: str = ""
    """RL: TensorBoard event files of episode returns and evaluations (torch.utils.tensorboard), relative to the
    config file's folder; empty = none."""


@dataclasses.dataclass
class TransferConfig:
    files: List[str] = dataclasses.field(default_factory=list)
    """Transfer-function files to load, relative to the package's transfer_functions/ or absolute."""
    watch: bool = True
    """Reload a file when it changes on disk."""
    watch_period_s: float = 0.5
    """How often file modification times are checked."""
    params: Dict[str, Any] = dataclasses.field(default_factory=dict)
    """Handed to every TF that has a ``params`` argument: the experiment's constants."""


@dataclasses.dataclass
class BagConfig:
    reader: str = "auto"
    """How bags are read: ``rosbags`` (pure Python, PyPI), ``rosbag`` (Debian's Python API) or ``auto``
    (rosbags where it is installed: 1.4 times faster through the VDP TFs here, ``results/rosbag/read.json``)."""
    remap: Dict[str, str] = dataclasses.field(default_factory=dict)
    """Bag topic -> the topic the TFs read (resolved, e.g. ``/robot1/odom: /husky/odom``), for a recording
    made under other names; topics not named are read as they are."""
    cache: bool = True
    """Keep the converted tensors of a bag data set, keyed by the bags (path, size, modification time), the
    TF files' contents and ``transfer.params``: the next run with the same ones starts at once."""
    cache_dir: str = ""
    """Folder of the cache entries (a folder of ``.npy`` files per key); empty = ``$ROS_HOME/tf_node/bag_cache``."""
    progress: bool = True
    """A progress bar (stderr) while a bag data set is read."""
    episode_starts: str = ""
    """RL rules: the bag topic of tf_node/EpisodeStart messages (a recording's ``~episode_starts``) that start
    the recorded episodes; empty = the one topic of that type the bags hold, if any (else an episode starts
    at the first state and again after each end, as the TFs say)."""
    reorder_s: float = 0.01
    """RL: rosbag records each topic from its own connection, so an unstamped command answering a state can be
    recorded up to a few ms before it; commands this close before a state are taken as its own answer, not
    the previous state's action. Keep it well under the control period."""


@dataclasses.dataclass
class RosConfig:
    queue_size: int = 1
    """Subscriber and publisher queue size of TF topics: 1 keeps only the newest world state."""
    tcp_nodelay: bool = True
    """Disable Nagle's algorithm on TF topics (lower latency for small messages)."""
    synchronous_publish: bool = True
    """Actions are written to the subscribers' sockets by the actor's own thread. rospy's default (a queue
    and a writer thread) costs the actor a thread hand-off under the interpreter lock, about 0.1 ms a step
    here (see the README's benchmark); the price is that a subscriber whose TCP buffer is full would block
    the actor."""


@dataclasses.dataclass
class RemoteConfig:
    """Actor-world pairs on other hosts than the learners' (:mod:`tf_node.remote`, docs/distributed.md).

    A one-host run (``role: local``, the default) never touches any of this: its actors and learners share
    memory as before."""
    role: str = "local"
    """``local`` (everything on this host), ``learner`` (this host's replay memory and learners take the
    experience of remote actor hosts and broadcast parameter versions to them; local actors may run beside
    them) or ``actor`` (this host's actors act on a local snapshot received from the learner host and send
    their experience there; no learners here)."""
    host: str = ""
    """This host's name in experience messages and in the learner host's counters; empty = ``ROS_IP``, else
    the hostname."""
    experience_topic: str = "/tf_node_remote/experience"
    """Where actor hosts send experience (tf_node/Experience) and the learner host listens."""
    parameters_topic: str = "/tf_node_remote/parameters"
    """The learner host's latched, versioned parameter topic (tf_node/Parameters)."""
    run_topic: str = "/tf_node_remote/run"
    """The learner run's id (std_msgs/String, latched) from the group's rank 0, so that the other learner hosts
    of a group (``learners.group``) accept experience acted on rank 0's broadcasts."""
    version_topic: str = "/tf_node/parameter_version"
    """The learner host's ``~parameter_version`` (std_msgs/UInt64): actor hosts read their version lag off it."""
    progress_topic: str = "/tf_node_remote/progress"
    """RL: the learner host's pace (tf_node/LearnerProgress: updates, transitions taken, learning on or off),
    which an actor host's rate limiter and random-action warm-up read. Each member of a learner group sends
    its own (name one per member, as ``experience_topic``): its replay is its own actor hosts' shard."""
    progress_period_s: float = 0.1
    """RL: the learner host sends its pace this often. An actor host sees the learners fall behind this much
    (plus ``batch_period_s`` and the link) late, so the ratio holds within that many transitions beyond
    ``learners.max_update_lag`` (docs/distributed.md)."""
    progress_timeout_s: float = 1.0
    """RL, actor host: with no pace heard for this long (link down, learner host restarting) the actors stop
    waiting for the learners; own rows sent longer ago than this and not yet counted there are taken as lost."""
    batch_rows: int = 50
    """An actor host sends its experience in batches of this many rows ..."""
    batch_period_s: float = 0.1
    """... or what it has after this long (a slow world still gets its rows across)."""
    publish_every_versions: int = 10
    """The learner host broadcasts the parameters every this many versions (K) ..."""
    publish_period_s: float = 0.1
    """... or, if fewer, once this long after the last broadcast when the version has moved (T)."""
    poll_period_s: float = 0.001
    """How often the learner host's broadcaster looks at the version counter (a shared-memory load)."""
    queue_size: int = 20
    """rospy queue of the experience publisher and subscriber: a stalled link drops the oldest batches
    instead of blocking the actor's thread."""


@dataclasses.dataclass
class NodeConfig:
    seed: int = 0
    """The experiment's one seed: model initialisation, replay sampling, offline splits, exploration."""
    algorithm: AlgorithmConfig = dataclasses.field(default_factory=AlgorithmConfig)
    model: ModelConfig = dataclasses.field(default_factory=ModelConfig)
    learners: LearnerConfig = dataclasses.field(default_factory=LearnerConfig)
    replay: ReplayConfig = dataclasses.field(default_factory=ReplayConfig)
    actors: ActorConfig = dataclasses.field(default_factory=ActorConfig)
    offline: OfflineConfig = dataclasses.field(default_factory=OfflineConfig)
    transfer: TransferConfig = dataclasses.field(default_factory=TransferConfig)
    evaluation: EvaluationConfig = dataclasses.field(default_factory=EvaluationConfig)
    episodes: EpisodeConfig = dataclasses.field(default_factory=EpisodeConfig)
    bags: BagConfig = dataclasses.field(default_factory=BagConfig)
    ros: RosConfig = dataclasses.field(default_factory=RosConfig)
    remote: RemoteConfig = dataclasses.field(default_factory=RemoteConfig)
    checkpoint_path: str = "tf_node_checkpoint.pt"
    """Default file for the save/load services, the batch runs' final checkpoint and, beside it, the automatic
    ones. Relative paths, here as everywhere in the config (data sets, ``log_csv``, ``episodes.eval_csv``,
    ``tensorboard_dir``, ``timing_log``), resolve against the config file's folder (the ``config_file``
    parameter the launch files set); without one, against the node's working directory (``$ROS_HOME``, by
    default ~/.ros, under roslaunch)."""
    load_checkpoint: str = ""
    """Checkpoint loaded at start-up, after the offline stage; empty = none; ``auto`` = the newest valid one
    of the automatic checkpoints and ``checkpoint_path`` (a truncated or corrupt file is named in the log and
    the one before it used; none at all = a fresh start), so a respawned node goes on where it was."""
    checkpoint_every_s: float = 300.0
    """Write an automatic checkpoint (model, optimizers, replay memory, version) every this many seconds next
    to ``checkpoint_path`` as ``<stem>-auto-<seq>-<crc32>.pt``, in a writer process off the actors' path;
    0 = only when asked. A ``kill -9`` of the node loses at most this much learning."""
    checkpoint_keep: int = 3
    """Automatic checkpoints kept (the oldest beyond this are deleted after each new one)."""
    stats_rate_hz: float = 2.0
    """Rate of the ~loss, ~learner_stats, ~actor_timing and ~status topics."""
    timing_log: str = ""
    """At shutdown, write every actor step's stage timings to this ``.npz`` (for the benchmark)."""
    make_data: str = ""
    """A Python module with its arguments (``tf_node.studies.vdp.dataset --out ../data/vdp --seed 0``) that makes
    the ``.npz`` data sets this config names (``offline.dataset``, ``offline.test_dataset``,
    ``evaluation.dataset``) when one is missing, as on a fresh clone (``data/`` is not in git): tf_node runs
    ``python -m <module> <arguments>`` once, in the config file's folder, logs that it did, and checks the data
    sets again. Empty = a missing data set stops the node at start."""
    config_dir: str = ""
    """Directory relative paths in the config resolve against (set by the loader, not by users)."""

    def resolve(self, path: str) -> str:
        """``path`` made absolute against the config file's directory."""
        if not path or os.path.isabs(path):
            return path
        return os.path.normpath(os.path.join(self.config_dir or os.getcwd(), os.path.expanduser(path)))


ALGORITHMS = ("supervised", "td3", "ddpg", "sac")


def action_bounds(config: NodeConfig):
    """(low, high) of an RL action, with the defaults of -1 and +1 filled in."""
    dim = config.model.output_shape[0]
    low = list(config.algorithm.action_low) or [-1.0] * dim
    high = list(config.algorithm.action_high) or [1.0] * dim
    return [float(v) for v in low], [float(v) for v in high]
