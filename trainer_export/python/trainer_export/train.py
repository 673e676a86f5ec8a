"""The trainers: DDQL (centralised net, one head per boat), its dueling
variant, and IDQL (one net per boat on its own image), all by the paper's
Algorithm 1: epsilon-greedy acting, one shared replay memory, a gradient step
per environment step, a double-DQN target per sample and per boat, Huber
loss, hard target sync.

Defaults are the paper's Table 2 and the authors' settings (design brief,
"Reference semantics"); every one is a flag of ``python -m trainer_export
train``. Every run is seeded: numpy, torch and the Rust environments.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import onnx
import torch
import torch.nn.functional as F
from onnx import numpy_helper
from tqdm import tqdm

from . import _env
from .evaluate import evaluate
from .nets import ACTIONS, ARCHITECTURES, FieldQNet, IndependentFieldQNets
from .replay import NStep, Replay


@dataclass
class TrainConfig:
    """One training run. Defaults: the paper (Table 2) and the authors' code."""

    map_dir: str
    agents: int = 3
    algorithm: str = "ddql"  # ddql | dueling | idql
    episodes: int = 3000
    seed: int = 0
    batteries: bool = False
    lr: float = 1e-4
    #: "constant" (the paper), or "linear" / "cosine" from ``lr`` at the
    #: first episode down to ``lr_final`` at the last.
    lr_schedule: str = "constant"
    lr_final: float = 1e-5
    gamma: float = 0.95
    batch_size: int = 32
    memory: int = 10_000
    epsilon_start: float = 0.99
    epsilon_end: float = 0.05
    #: Fraction of the episodes over which epsilon decays linearly.
    epsilon_fraction: float = 0.4
    #: Hard copy of the online net into the target net every N episodes.
    target_sync_episodes: int = 100
    #: Gradient steps per environment step (Algorithm 1: one); a fraction
    #: (0.25) takes one step every 1/fraction environment steps.
    grad_steps_per_env_step: float = 1.0
    #: Steps of reward summed before bootstrapping (Algorithm 1: one).
    n_step: int = 1
    #: Fraction of training episodes played by the rollout planner
    #: (``firmware_sim``'s ``rollout`` baseline) instead of epsilon-greedy on
    #: the net: demonstrations in the same replay memory, learnt from by
    #: the same double-DQN target (the paper: none). Drawn per episode.
    demo_fraction: float = 0.0
    #: Rollouts per candidate move of the planner in those episodes.
    demo_samples: int = 32
    #: Label every state the learner visits with the fleet planner's moves
    #: (this many iterations per decision; 0: off) and add DQfD's
    #: large-margin loss: for each boat, max_a [Q(s, a) + margin·(a ≠ a_E)]
    #: − Q(s, a_E), a_E the planner's move (Hester et al., AAAI 2018).
    planner_labels: int = 0
    #: Those labels from a planner that also offers the plan it chose at
    #: the episode's step before as a warm start (``firmware_sim``'s
    #: ``planner-carry``): a teacher that keeps to its plan. It plans on
    #: the ground truth, one view for the whole fleet, so nothing can plan
    #: apart; the boats' own planner never carries a plan.
    planner_labels_carry: bool = False
    #: Those labels from a planner that also offers the learner's own
    #: joint move (its Q-values through the conflict rule, as it acts) as
    #: a warm start: the planner a boat runs beside its network
    #: (``firmware_sim evaluate --policy NET --planner I``), a teacher that
    #: improves as the learner does.
    planner_labels_offer: bool = False
    #: The margin of that loss and its weight next to the TD loss.
    margin: float = 0.8
    margin_weight: float = 1.0
    #: Each move's margin from the planner's objective instead: the gap
    #: between what the planner's move and this move are worth to its plan
    #: as the boat's first move, capped at ``margin`` — a near-equal move
    #: is not pushed a full margin below the label (the fixed margin's
    #: noise where the planner's choice is a near tie).
    graded_margin: bool = False
    #: Explore and bootstrap over legal moves only (those that stay on the
    #: water), as the boats act: a random move is drawn among them, and the
    #: double-DQN target's argmax at s' is taken among them (the paper: all
    #: eight moves in both).
    legal_moves: bool = False
    #: Environments stepped together (the paper: one).
    envs: int = 1
    #: Transitions collected before the first gradient step.
    warmup: int = 32
    filters: int = 16
    hidden: int = 512
    #: "dense": the paper's trunk (one convolution, three dense layers);
    #: "field": fully convolutional, each boat's head read at its own cell
    #: (nets.FieldQNet; for idql, nets.IndependentFieldQNets: one such net
    #: per boat, read at the viewer's cell of its ego image).
    trunk: str = "dense"
    #: Convolutions of the "field" trunk.
    conv_layers: int = 4
    #: Their dilations, comma-separated, one per layer ("": all 1). The
    #: receptive field's radius is their sum: "1,2,4,1" sees 8 cells away.
    dilations: str = ""
    mission_steps: int = 30
    failure_probability: float = 0.05
    threads: int = 2
    #: Evaluate (100 greedy episodes, seed ``eval_seed``) every N episodes.
    eval_every: int = 250
    eval_episodes: int = 100
    eval_seed: int = 1
    #: Stop early once this wall time (s) is spent (0: no limit).
    max_seconds: float = 0.0
    #: Start from this checkpoint (a run's ``best.pt``) or exported policy
    #: (``NAME.onnx``) instead of a fresh net; same algorithm, agents,
    #: batteries and net, any map. The summary then counts the episodes and
    #: wall time of the run that made it (its ``summary.json`` beside the
    #: checkpoint, the model's ``training`` metadata) as well.
    init_from: str = ""
    #: Also keep the net of every periodic evaluation, as
    #: ``checkpoints/episode_E.pt`` with its counters in ``episode_E.json``
    #: (``export --episode E``): to find, held out, when a run first passed
    #: a mark, which the best evaluation alone cannot say.
    keep_checkpoints: bool = False
    run_dir: str = "runs/run"
    progress: bool = True

    @property
    def view(self) -> str:
        return "per_boat" if self.algorithm == "idql" else "shared"


@dataclass
class TrainResult:
    net: torch.nn.Module
    summary: dict = field(default_factory=dict)


def _epsilon(cfg: TrainConfig, episode: int) -> float:
    span = max(1.0, cfg.epsilon_fraction * cfg.episodes)
    frac = min(1.0, episode / span)
    return cfg.epsilon_start + (cfg.epsilon_end - cfg.epsilon_start) * frac


def _learning_rate(cfg: TrainConfig, episode: int) -> float:
    frac = min(1.0, episode / max(1, cfg.episodes))
    if cfg.lr_schedule == "constant":
        return cfg.lr
    if cfg.lr_schedule == "linear":
        return cfg.lr + (cfg.lr_final - cfg.lr) * frac
    if cfg.lr_schedule == "cosine":
        return cfg.lr_final + 0.5 * (cfg.lr - cfg.lr_final) * (1.0 + np.cos(np.pi * frac))
    raise ValueError(f"lr schedule {cfg.lr_schedule!r}: expected 'constant', 'linear' or 'cosine'")


def _initial_state(cfg: TrainConfig, net: torch.nn.Module) -> dict | None:
    """Loads ``cfg.init_from`` into ``net``; returns the summary of the run
    that wrote it (None without ``init_from``). A run's checkpoint
    (``best.pt``, with its ``summary.json`` beside it) or an exported policy
    (``NAME.onnx``: its weights and its ``training`` metadata), of the
    same algorithm, fleet size, batteries and trunk; the map may differ,
    since the field trunk's weights do not depend on the grid."""
    if not cfg.init_from:
        return None
    path = Path(cfg.init_from)
    if path.suffix == ".onnx":
        state, summary = _exported_state(path, net)
    else:
        state, summary = _checkpoint_state(path)
    try:
        net.load_state_dict(state)
    except RuntimeError as err:
        first = str(err).strip().splitlines()[0]
        raise ValueError(f"init from {path}: does not fit a {cfg.algorithm} {cfg.trunk} net for "
                         f"{cfg.agents} boats ({first})") from None
    for key in ("algorithm", "agents", "batteries"):
        if summary.get(key) != getattr(cfg, key):
            raise ValueError(f"init from {path}: trained with {key} = {summary.get(key)!r}, "
                             f"this run has {getattr(cfg, key)!r}")
    # What the weights cannot tell (another trunk has other weights, and
    # another architecture name): the dilations. A net of other dilations
    # would load, and compute something else.
    made = summary.get("hyperparameters", {})
    if "dilations" in made:
        theirs = _dilations(made["dilations"]) or [1] * made.get("conv_layers", cfg.conv_layers)
        ours = _dilations(cfg.dilations) or [1] * cfg.conv_layers
        if theirs != ours:
            raise ValueError(f"init from {path}: trained with dilations {theirs}, this run has {ours} "
                             "(--dilations as the net it starts from)")
    return summary


def _checkpoint_state(path: Path) -> tuple[dict, dict]:
    """A run's ``best.pt`` and the summary of that run."""
    try:
        state = torch.load(path, weights_only=True)
    except FileNotFoundError:
        raise FileNotFoundError(f"init from {path}: no such checkpoint") from None
    except Exception as err:  # torch raises several types for a bad file
        raise ValueError(f"init from {path}: not a checkpoint ({err})") from None
    prior = path.with_name("summary.json")
    if not prior.exists():
        raise FileNotFoundError(f"init from {path}: no summary.json beside it (its training would go uncounted)")
    return state, json.loads(prior.read_text())


def _exported_state(path: Path, net: torch.nn.Module) -> tuple[dict, dict]:
    """The weights of an exported policy, by the names the export gave
    them (the net's own parameter names; buffers stay the net's own), and
    its ``training`` summary, with the map it was trained on."""
    try:
        model = onnx.load(str(path))
    except FileNotFoundError:
        raise FileNotFoundError(f"init from {path}: no such model") from None
    except Exception as err:  # protobuf raises several types for a bad file
        raise ValueError(f"init from {path}: not an ONNX model ({err})") from None
    props = {p.key: p.value for p in model.metadata_props}
    if props.get("architecture") != net.architecture:
        raise ValueError(f"init from {path}: architecture = {props.get('architecture')!r}, "
                         f"this run's net is {net.architecture!r}")
    try:
        summary = json.loads(props["training"])
    except (KeyError, ValueError):
        raise ValueError(f"init from {path}: metadata 'training' missing or not JSON "
                         "(expected a policy exported by this trainer)") from None
    summary.setdefault("map", props.get("map_name"))
    weights = {w.name: w for w in model.graph.initializer}
    state = net.state_dict()
    for name in dict(net.named_parameters()):
        if name not in weights:
            raise ValueError(f"init from {path}: no weights named {name!r} "
                             f"(expected a {net.architecture} policy exported by this trainer)")
        state[name] = torch.from_numpy(numpy_helper.to_array(weights[name]).copy())
    return state, summary


def _seed_everything(seed: int) -> np.random.Generator:
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True)
    return np.random.default_rng(seed)


def _dilations(text: str) -> list[int] | None:
    if not text.strip():
        return None
    try:
        return [int(d) for d in text.split(",")]
    except ValueError:
        raise ValueError(f"dilations {text!r}: expected whole numbers separated by commas, as 1,2,4,1") from None


def make_net(cfg: TrainConfig, image_shape) -> torch.nn.Module:
    c, h, w = image_shape
    if cfg.trunk == "field":
        if cfg.algorithm == "idql":
            # The ego view paints the viewer in the first boat colour.
            return IndependentFieldQNets(c, h, w, cfg.agents, _env.contract()["agent_colours"][0],
                                         filters=cfg.filters, layers=cfg.conv_layers,
                                         dilations=_dilations(cfg.dilations))
        return FieldQNet(c, h, w, cfg.agents, _env.contract()["agent_colours"], filters=cfg.filters,
                         layers=cfg.conv_layers, dueling=cfg.algorithm == "dueling",
                         dilations=_dilations(cfg.dilations))
    if cfg.trunk != "dense":
        raise ValueError(f"trunk {cfg.trunk!r}: expected 'dense' or 'field'")
    if cfg.dilations.strip():
        raise ValueError(f"dilations {cfg.dilations!r}: for the 'field' trunk (the dense trunk has one convolution)")
    arch = ARCHITECTURES[cfg.algorithm]
    return arch(c, h, w, cfg.agents, filters=cfg.filters, hidden=cfg.hidden)


def margin_loss(q_all: torch.Tensor, label: torch.Tensor, margin: float | torch.Tensor) -> torch.Tensor:
    """DQfD's large-margin loss, per boat: ``max_a [Q(s,a) + margin(a)·(a ≠
    a_E)] − Q(s, a_E)``, averaged over the (sample, boat) pairs that have
    a label (``label`` ≥ 0); 0 when none has. ``q_all``: [B, N, actions];
    ``margin``: one for every move, or one per move ([B, N, actions])."""
    has = label >= 0
    if not bool(has.any()):
        return q_all.sum() * 0.0
    safe = label.clamp(min=0)
    bonus = torch.zeros_like(q_all) + margin
    bonus.scatter_(2, safe.unsqueeze(2), 0.0)
    worst = (q_all + bonus).max(dim=2).values  # [B, N]
    expert = q_all.gather(2, safe.unsqueeze(2)).squeeze(2)
    return (worst - expert)[has].mean()


def graded_margins(label: np.ndarray, values: np.ndarray, cap: float) -> np.ndarray:
    """Each move's margin below the label: ``min(cap, V(label) − V(move))``
    and at least 0, ``values`` [..., 8] what each move is worth to the
    planner's plan; ``cap`` where a value is unknown (NaN) and for rows
    without a label (``label`` < 0: unused by the loss)."""
    safe = np.clip(label, 0, None)[..., None]
    chosen = np.take_along_axis(values, safe, axis=-1)
    gap = np.clip(chosen - values, 0.0, cap)
    gap = np.where(np.isnan(gap), cap, gap)
    np.put_along_axis(gap, safe, 0.0, axis=-1)
    return np.where(label[..., None] < 0, cap, gap).astype(np.float32)


def legal_argmax(q: torch.Tensor, legal: torch.Tensor) -> torch.Tensor:
    """The argmax over the last axis among the ``legal`` entries (all of
    them where a row has none legal), keeping that axis: [..., 1]."""
    none = ~legal.any(dim=-1, keepdim=True)
    allowed = legal | none
    return q.masked_fill(~allowed, -torch.inf).argmax(dim=-1, keepdim=True)


def random_legal(rng: np.random.Generator, legal: np.ndarray) -> np.ndarray:
    """A uniformly random legal move per row of ``legal`` ([..., 8] bool;
    any move where a row has none legal)."""
    draw = rng.random(legal.shape)
    allowed = legal | ~legal.any(axis=-1, keepdims=True)
    return np.where(allowed, draw, -1.0).argmax(axis=-1)


def _gradient_step(net, target, optimiser, replay: Replay, cfg: TrainConfig) -> float:
    s, a, r, s2, done, discount, label, legal2, margins = replay.sample(cfg.batch_size)
    q_all = net(s)
    q = q_all.gather(2, a.unsqueeze(2)).squeeze(2)  # [B, N]
    with torch.no_grad():
        # Double DQN, per sample and per boat: the online net picks a'
        # (among the legal moves with ``legal_moves``), the target net values it.
        online = net(s2)
        best = legal_argmax(online, legal2) if cfg.legal_moves else online.argmax(dim=2, keepdim=True)  # [B, N, 1]
        next_q = target(s2).gather(2, best).squeeze(2)  # [B, N]
        y = r + (discount * (1.0 - done)).unsqueeze(1) * next_q
    loss = F.smooth_l1_loss(q, y)
    if cfg.planner_labels:
        margin = margins if cfg.graded_margin else cfg.margin
        loss = loss + cfg.margin_weight * margin_loss(q_all, label, margin)
    optimiser.zero_grad(set_to_none=True)
    loss.backward()
    optimiser.step()
    return loss.item()


def train(cfg: TrainConfig) -> TrainResult:
    """Trains one policy; writes ``episodes.csv``, ``eval.csv``,
    ``learning_curve.png``, ``config.json`` and ``best.pt`` into
    ``cfg.run_dir``; returns the best network (by the periodic evaluation)
    and the training summary."""
    if cfg.algorithm not in ARCHITECTURES:
        raise ValueError(f"algorithm {cfg.algorithm!r}: expected one of {sorted(ARCHITECTURES)}")
    torch.set_num_threads(cfg.threads)
    rng = _seed_everything(cfg.seed)
    run = Path(cfg.run_dir)
    if cfg.keep_checkpoints and any((run / "checkpoints").glob("episode_*")):
        raise ValueError(f"keep checkpoints: {run / 'checkpoints'} holds an earlier run's; expected an empty folder "
                         "(remove it or choose another --run-dir)")
    run.mkdir(parents=True, exist_ok=True)
    (run / "config.json").write_text(json.dumps(dataclasses.asdict(cfg), indent=2))

    env = _env.BatchEnv(cfg.map_dir, cfg.agents, cfg.envs, cfg.seed, batteries=cfg.batteries, view=cfg.view,
                        failure_probability=cfg.failure_probability, mission_steps=cfg.mission_steps)
    net = make_net(cfg, env.image_shape)
    _learning_rate(cfg, 0)  # rejects an unknown schedule before any work
    prior = _initial_state(cfg, net)
    target = copy.deepcopy(net)
    try:
        optimiser = torch.optim.Adam(net.parameters(), lr=cfg.lr, fused=True)
    except (RuntimeError, TypeError):
        optimiser = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    obs = env.reset()
    legal = env.legal_moves() if cfg.legal_moves else None
    replay = Replay(cfg.memory, obs.shape[1:], cfg.agents, rng)
    nstep = NStep(cfg.n_step, cfg.gamma, cfg.envs, replay)
    if cfg.grad_steps_per_env_step <= 0:
        raise ValueError(f"grad steps per env step {cfg.grad_steps_per_env_step}: expected > 0")
    owed = 0.0  # gradient steps earned and not yet taken
    if not 0.0 <= cfg.demo_fraction <= 1.0:
        raise ValueError(f"demo fraction {cfg.demo_fraction}: expected 0..1")
    if cfg.demo_fraction > 0 and cfg.demo_samples < 1:
        raise ValueError(f"demo samples {cfg.demo_samples}: expected at least 1")
    if cfg.planner_labels < 0 or cfg.margin < 0 or cfg.margin_weight < 0:
        raise ValueError(f"planner labels {cfg.planner_labels}, margin {cfg.margin}, margin weight "
                         f"{cfg.margin_weight}: expected ≥ 0")
    if cfg.graded_margin and not cfg.planner_labels:
        raise ValueError("graded margin: expected planner labels > 0 (the planner whose objective grades them)")
    if cfg.planner_labels_carry and not cfg.planner_labels:
        raise ValueError("planner labels carry: expected planner labels > 0 (the planner whose plan is carried)")
    if cfg.planner_labels_offer and not cfg.planner_labels:
        raise ValueError("planner labels offer: expected planner labels > 0 (the planner offered the move)")
    if cfg.planner_labels and cfg.algorithm == "idql":
        raise ValueError("planner labels: for ddql and dueling (one net commanding the fleet)")

    def draw_demo() -> bool:
        # No draw at all without demonstrations: the paper's runs keep their stream.
        return cfg.demo_fraction > 0 and rng.random() < cfg.demo_fraction

    demo = np.array([draw_demo() for _ in range(cfg.envs)], dtype=bool)

    start = time.monotonic()
    episode = 0
    best_eval = -float("inf")
    best_state = copy.deepcopy(net.state_dict())
    evals = []
    grad_steps = 0
    env_steps = 0  # environment steps, all environments together
    # A gradient step of IDQL's packed graph updates every boat's own
    # network: the paper's IDQL takes one optimisation step per boat.
    updates_per_step = cfg.agents if cfg.algorithm == "idql" else 1
    # A continued run counts the training of the stage it started from.
    before = _before(prior, updates_per_step)
    episodes_file = open(run / "episodes.csv", "w", newline="")
    ep_csv = csv.writer(episodes_file)
    ep_csv.writerow(["episode", "reward", "mu", "collisions", "illegal", "epsilon", "wall_s", "demo"])

    def periodic_eval() -> None:
        nonlocal best_eval, best_state
        row = evaluate(net, cfg.map_dir, cfg.agents, cfg.eval_episodes, cfg.eval_seed,
                       batteries=cfg.batteries, view=cfg.view, mission_steps=cfg.mission_steps)
        row.update(episode=episode, wall_s=time.monotonic() - start, env_steps=env_steps,
                   gradient_steps=grad_steps, network_updates=grad_steps * updates_per_step)
        evals.append(row)
        print(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in row.items()}), flush=True)
        if cfg.keep_checkpoints:
            keep_checkpoint(run, net, row, before)
        if row["r_mean"] > best_eval:
            best_eval = row["r_mean"]
            best_state = copy.deepcopy(net.state_dict())

    if prior:
        periodic_eval()  # the net it starts from is a candidate too: never export worse
    bar = tqdm(total=cfg.episodes, desc=f"{cfg.algorithm} N={cfg.agents}", disable=None if cfg.progress else True, unit="ep")
    recent = []
    try:
        while episode < cfg.episodes:
            eps = _epsilon(cfg, episode)
            lr = _learning_rate(cfg, episode)
            for group in optimiser.param_groups:
                group["lr"] = lr
            with torch.no_grad():
                q = net(torch.from_numpy(obs)).numpy()
            # Act as the boats do: Q-values through the conflict rule; where
            # it would stay (no allowed move), the raw argmax (the network
            # has no stay action to learn; with ``legal_moves``, among the
            # legal moves).
            greedy = env.decide(np.ascontiguousarray(q, dtype=np.float32))
            offer = greedy if cfg.planner_labels_offer else None
            if cfg.legal_moves:
                stuck = legal_argmax(torch.from_numpy(q), torch.from_numpy(legal)).squeeze(-1).numpy()
            else:
                stuck = q.argmax(axis=2)
            greedy = np.where(greedy == ACTIONS, stuck, greedy)
            explore = rng.random(greedy.shape) < eps
            if cfg.legal_moves:
                random_moves = random_legal(rng, legal)
            else:
                random_moves = rng.integers(0, ACTIONS, size=greedy.shape)
            actions = np.where(explore, random_moves, greedy).astype(np.int64)
            if demo.any():
                planned = env.plan(cfg.demo_samples)
                planned = np.where(planned == ACTIONS, q.argmax(axis=2), planned)
                actions = np.where(demo[:, None], planned, actions).astype(np.int64)
            labels = margins = None
            if cfg.planner_labels:
                planned = env.plan_fleet(cfg.planner_labels, cfg.threads, carry=cfg.planner_labels_carry,
                                         values=cfg.graded_margin, first=offer)
                labels, values = planned if cfg.graded_margin else (planned, None)
                labels = np.where(labels == ACTIONS, -1, labels).astype(np.int64)
                if values is not None:
                    margins = graded_margins(labels, values, cfg.margin)
            next_obs, rewards, dones, finished = env.step(actions)
            env_steps += cfg.envs
            next_legal = env.legal_moves() if cfg.legal_moves else None
            nstep.add(obs, actions, rewards, next_obs, dones, labels, next_legal, margins)
            obs, legal = next_obs, next_legal
            if len(replay) >= max(cfg.warmup, cfg.batch_size):
                owed += cfg.envs * cfg.grad_steps_per_env_step
                while owed >= 1.0:
                    owed -= 1.0
                    _gradient_step(net, target, optimiser, replay, cfg)
                    grad_steps += 1
            for (k, reward, mu, collisions, illegal) in finished:
                episode += 1
                if not demo[k]:
                    recent.append(reward)  # the learner's own episodes
                ep_csv.writerow([episode, f"{reward:.4f}", f"{mu:.4f}", collisions, illegal, f"{eps:.4f}",
                                 f"{time.monotonic() - start:.2f}", int(demo[k])])
                demo[k] = draw_demo()
                bar.update(1)
                if episode % cfg.target_sync_episodes == 0:
                    target.load_state_dict(net.state_dict())
                if episode % cfg.eval_every == 0 or episode == cfg.episodes:
                    episodes_file.flush()
                    periodic_eval()
                    bar.set_postfix(eval=f"{evals[-1]['r_mean']:.2f}", best=f"{best_eval:.2f}",
                                    train=f"{np.mean(recent[-100:]) if recent else float('nan'):.2f}")
                if episode >= cfg.episodes:
                    break
            if cfg.max_seconds and time.monotonic() - start > cfg.max_seconds:
                break
    finally:
        bar.close()
        episodes_file.close()
    wall = time.monotonic() - start
    with open(run / "eval.csv", "w", newline="") as f:
        if evals:
            w = csv.DictWriter(f, fieldnames=list(evals[0].keys()))
            w.writeheader()
            w.writerows(evals)
    net.load_state_dict(best_state)
    torch.save(best_state, run / "best.pt")
    summary = {
        **run_identity(cfg),
        **_counters(dict(episode=episode, wall_s=wall, gradient_steps=grad_steps, env_steps=env_steps,
                         network_updates=grad_steps * updates_per_step), before),
        "final_mean_reward": round(float(np.mean(recent[-100:])) if recent else 0.0, 4),
        "best_eval_mean_reward": round(best_eval, 4),
        "best_eval_episode": _best_episode(evals, best_eval, before, prior),
        "eval_seed": cfg.eval_seed,
        "hyperparameters": {k: v for k, v in dataclasses.asdict(cfg).items()
                            if k not in ("map_dir", "run_dir", "progress")},
    }
    if prior:
        # The stage this run continued, as it was recorded (nested stages too).
        summary["init_from"] = prior
    (run / "summary.json").write_text(json.dumps(summary, indent=2))
    plot_learning_curve(run)
    return TrainResult(net=net, summary=summary)


def run_identity(cfg: TrainConfig) -> dict:
    """What a run summary opens with: the algorithm, the fleet, the seed,
    batteries and the map. ``--init-from`` holds the algorithm, the fleet
    and batteries of the run it continues to this run's; the seed and the
    map may differ."""
    return {"algorithm": cfg.algorithm, "agents": cfg.agents, "seed": cfg.seed, "batteries": cfg.batteries,
            "map": _env.map_info(cfg.map_dir)["name"]}


def _best_episode(evals: list[dict], best_eval: float, before: dict, prior: dict | None) -> int | None:
    """The training episode at which the exported net was made: its
    evaluation's, counted from the first stage — or, for a continued run
    whose starting net stayed the best (its evaluation at episode 0), the
    episode at which the stage it started from made that net."""
    for e in evals:
        if e["r_mean"] == best_eval:
            if prior and e["episode"] == 0:
                return prior.get("best_eval_episode")
            return e["episode"] + before["episodes"]
    return None


def _before(prior: dict | None, updates_per_step: int) -> dict:
    """What a continued run counts of the stage it started from (zeros
    for a fresh run)."""
    before = prior or {"episodes": 0, "wall_time_s": 0.0, "gradient_steps": 0}
    return {"env_steps": 0, "network_updates": before["gradient_steps"] * updates_per_step, **before}


def _counters(at: dict, before: dict) -> dict:
    """The summary's training counters at a point of this run (``at``:
    its episode, wall_s, gradient_steps, env_steps and network_updates,
    as an evaluation row has them), ``before`` added."""
    return {
        "episodes": at["episode"] + before["episodes"],
        "wall_time_s": round(at["wall_s"] + before["wall_time_s"], 1),
        "gradient_steps": at["gradient_steps"] + before["gradient_steps"],
        "env_steps": at["env_steps"] + before["env_steps"],
        "network_updates": at["network_updates"] + before["network_updates"],
    }


def keep_checkpoint(run: Path, net: torch.nn.Module, row: dict, before: dict) -> None:
    """``run/checkpoints/episode_E.pt`` (``net``'s weights now, at the
    evaluation ``row``) and ``episode_E.json``: the summary's counters
    at that point, ``before`` (the stage a continued run started from)
    included."""
    folder = run / "checkpoints"
    folder.mkdir(exist_ok=True)
    counters = {**_counters(row, before), "eval_mean_reward": round(row["r_mean"], 4)}
    torch.save(net.state_dict(), folder / f"episode_{row['episode']}.pt")
    (folder / f"episode_{row['episode']}.json").write_text(json.dumps(counters, indent=2))


def learning_curve_title(run: Path) -> str:
    """What a learning curve is of, from the run's ``config.json``: the
    method, fleet size, map, seed, batteries and trunk."""
    path = run / "config.json"
    if not path.exists():
        return f"learning curve of {run.name}"
    c = json.loads(path.read_text())
    parts = [f"{str(c.get('algorithm', '?')).upper()} learning curve", f"N = {c.get('agents', '?')}",
             f"map {Path(str(c.get('map_dir', '?'))).name}", f"seed {c.get('seed', '?')}"]
    if c.get("trunk"):
        parts.append(f"{c['trunk']} trunk")
    if c.get("batteries"):
        parts.append("batteries")
    return " · ".join(parts)


def evaluation_label(evals: list[dict]) -> str:
    """The legend of a run's periodic evaluations (``eval.csv`` rows, all
    of one run's setting): how many greedy episodes each one played."""
    return f"greedy evaluation ({evals[0]['episodes']} episodes)"


def plot_learning_curve(run: Path) -> None:
    """``learning_curve.png``: per-episode reward, its 100-episode mean, and
    the periodic greedy evaluations (the paper's Fig. 12)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader(open(run / "episodes.csv")))
    demos = [r for r in rows if r.get("demo") == "1"]
    rows = [r for r in rows if r.get("demo") != "1"]
    if not rows:
        return
    ep = np.array([int(r["episode"]) for r in rows])
    reward = np.array([float(r["reward"]) for r in rows])
    k = min(100, len(reward))
    smooth = np.convolve(reward, np.ones(k) / k, mode="valid")
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(ep, reward, color="0.8", lw=0.5, label="episode reward (training, epsilon-greedy)")
    if demos:
        ax.plot([int(r["episode"]) for r in demos], [float(r["reward"]) for r in demos], ".", color="C2", ms=2,
                alpha=0.5, label="planner demonstration episodes")
    ax.plot(ep[k - 1:], smooth, color="C0", label=f"{k}-episode mean")
    evals = list(csv.DictReader(open(run / "eval.csv"))) if (run / "eval.csv").exists() else []
    if evals:
        ax.plot([int(e["episode"]) for e in evals], [float(e["r_mean"]) for e in evals], "o-", color="C3",
                label=evaluation_label(evals))
    ax.set_title(learning_curve_title(run), fontsize=10)
    ax.set_xlabel("episode")
    ax.set_ylabel("accumulated reward R (eq. 7)")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(run / "learning_curve.png", dpi=120)
    plt.close(fig)
