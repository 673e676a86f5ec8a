"""trainer_export against its contract: the binding is the Rust environment
bit for bit, training is deterministic, and an export carries the model
contract and golden vectors that ONNX Runtime reproduces."""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from trainer_export import _env, golden
from trainer_export.export import export_policy
from trainer_export.nets import ACTIONS, DuelingQNet, FieldQNet, IndependentFieldQNets
from trainer_export.replay import NStep, Replay
from trainer_export.evaluate import evaluate
from trainer_export.train import (TrainConfig, _initial_state, _learning_rate, evaluation_label, graded_margins,
                                   learning_curve_title, legal_argmax, make_net, margin_loss, random_legal, train)

REPO = Path(__file__).resolve().parents[2]
MAP = str(REPO / "maps" / "ypacarai_14x10")

#: Named tolerance for PyTorch vs ONNX Runtime on the same CPU (f32).
CLOSE_ABS = 1e-4

REQUIRED_KEYS = {
    "contract_version", "observation_encoding", "observation_version", "input_layout", "grid_rows",
    "grid_cols", "map_name", "map_fingerprint", "agents", "action_order", "max_idleness", "architecture",
    "training",
}


def _binary(name: str) -> str:
    """`$LAKEPATROL_<NAME>`, or the debug build under the cargo target dir."""
    variable = f"LAKEPATROL_{name.upper()}"
    path = os.environ.get(variable)
    if not path:
        target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
        path = str(target / "debug" / name)
    assert Path(path).exists(), f"{name} binary not found at {path}: build it or set {variable}"
    return path


def firmware_sim() -> str:
    return _binary("firmware_sim")


def assert_tract_reproduces_the_golden_vectors(model: Path) -> None:
    """The boat's runtime (`onboard verify-model`, tract) passes on an export."""
    verify = subprocess.run([_binary("onboard"), "verify-model", str(model), "--runtime", "tract"],
                            capture_output=True, text=True)
    assert verify.returncode == 0 and "PASS" in verify.stdout, verify.stdout + verify.stderr


def rows_but_wall_time(path: Path) -> list[dict]:
    """A run's CSV log without its wall-time column (the one column two
    identical runs may differ in)."""
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(open(path))]


def tiny(tmp_path: Path, **over) -> TrainConfig:
    cfg = dict(map_dir=MAP, agents=2, episodes=8, hidden=32, memory=500, eval_every=4, eval_episodes=8,
               target_sync_episodes=4, threads=1, progress=False, run_dir=str(tmp_path / "run"))
    cfg.update(over)
    return TrainConfig(**cfg)


@pytest.mark.parametrize("view,batteries", [("shared", False), ("shared", True), ("per_boat", True)])
def test_binding_observations_equal_the_rust_observation_function_bit_for_bit(tmp_path, view, batteries):
    out = tmp_path / "rollout.bin"
    cmd = [firmware_sim(), "rollout", "--map", MAP, "--agents", "3", "--seed", "4", "--view", view,
           "--out", str(out)] + (["--battery"] if batteries else [])
    subprocess.run(cmd, check=True)
    rust = np.frombuffer(out.read_bytes(), dtype="<f4")
    env = _env.BatchEnv(MAP, 3, 1, 4, batteries=batteries, view=view)
    frames = [env.observe().copy()]
    for k in range(30):
        actions = np.array([[(3 * k + 5 * i) % 8 for i in range(3)]], dtype=np.int64)
        obs, _, dones, finished = env.step(actions)
        if k < 29:
            frames.append(obs.copy())
    # The binding restarts a finished environment: its last frame is a new
    # episode's, so compare up to the last step before the end.
    ours = np.concatenate([f.reshape(-1) for f in frames])
    assert dones[0] and len(finished) == 1
    assert ours.dtype == np.float32
    assert np.array_equal(ours.view(np.uint32), rust[: ours.size].view(np.uint32))
    if batteries:
        dead = np.array([0.8, 0.3, 0.8], np.float32)
        img = frames[-1].reshape(-1, 3, 14, 10)[0]
        assert (np.all(img == dead[:, None, None], axis=0)).any(), "a dead boat is painted"


def test_binding_refuses_bad_input_with_a_reason():
    with pytest.raises(ValueError, match="9 boats"):
        _env.BatchEnv(MAP, 9, 1, 0)
    with pytest.raises(ValueError, match="view"):
        _env.BatchEnv(MAP, 2, 1, 0, view="sideways")
    env = _env.BatchEnv(MAP, 2, 2, 0)
    with pytest.raises(ValueError, match="not a move code"):
        env.step(np.array([[0, 9], [0, 0]], dtype=np.int64))
    with pytest.raises(ValueError, match="actions"):
        env.step(np.zeros((2, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="cannot read"):
        _env.map_info(str(REPO / "maps" / "nowhere"))


def test_the_trainer_trains_and_exports_on_an_imported_lake(tmp_path):
    """The binding loads any map folder: the imported example lake (12×11,
    its own [geo]) trains, and the export is bound to that map."""
    lake = str(REPO / "maps" / "trefoil_lake")
    cfg = tiny(tmp_path, map_dir=lake, trunk="field", filters=8, conv_layers=2)
    result = train(cfg)
    model, _ = export_policy(result.net, tmp_path / "models", "lake", lake, cfg.agents, result.summary)
    props = {p.key: p.value for p in onnx.load(str(model)).metadata_props}
    assert (props["map_name"], props["grid_rows"], props["grid_cols"]) == ("trefoil_lake", "12", "11")
    assert props["map_fingerprint"] == _env.map_info(lake)["fingerprint"]
    assert props["map_fingerprint"] != _env.map_info(MAP)["fingerprint"]


def test_training_is_deterministic_for_a_seed(tmp_path):
    a = train(tiny(tmp_path / "a", seed=3)).net.state_dict()
    b = train(tiny(tmp_path / "b", seed=3)).net.state_dict()
    c = train(tiny(tmp_path / "c", seed=4)).net.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)
    # The episode logs are equal but for the wall time.
    def log(run: str) -> list[dict]:
        return rows_but_wall_time(tmp_path / run / "run" / "episodes.csv")

    assert log("a") == log("b") and len(log("a")) == 8


@pytest.mark.parametrize("algorithm,trunk", [("ddql", "dense"), ("dueling", "dense"), ("idql", "dense"),
                                             ("ddql", "field"), ("dueling", "field"), ("idql", "field"),
                                             ("ddql", "field-dilated")])
def test_smoke_train_export_and_onnxruntime_reproduces_the_golden_vectors(tmp_path, algorithm, trunk):
    extra = dict(filters=8, conv_layers=2) if trunk.startswith("field") else {}
    if trunk == "field-dilated":
        trunk, extra["dilations"] = "field", "1,3"
    cfg = tiny(tmp_path, algorithm=algorithm, trunk=trunk, **extra)
    result = train(cfg)
    run = Path(cfg.run_dir)
    for name in ["episodes.csv", "eval.csv", "learning_curve.png", "summary.json", "config.json", "best.pt"]:
        assert (run / name).exists(), name
    assert len((run / "episodes.csv").read_text().splitlines()) == 1 + cfg.episodes
    # The curve says what it is of without the run folder beside it.
    title = learning_curve_title(run)
    assert title.startswith(f"{algorithm.upper()} learning curve · N = {cfg.agents} · map ypacarai_14x10 · seed "), title
    assert f"{trunk} trunk" in title, title
    # Its legend says how many episodes each evaluation played (the run's setting, not a fixed 100).
    label = evaluation_label(list(csv.DictReader(open(run / "eval.csv"))))
    assert label == f"greedy evaluation ({cfg.eval_episodes} episodes)", label
    model, gold = export_policy(result.net, tmp_path / "models", "smoke", MAP, cfg.agents, result.summary)

    m = onnx.load(str(model))
    assert m.opset_import[0].version >= 17
    props = {p.key: p.value for p in m.metadata_props}
    assert REQUIRED_KEYS <= props.keys()
    info = _env.map_info(MAP)
    assert props["map_fingerprint"] == info["fingerprint"]
    assert props["agents"] == "2" and props["grid_rows"] == "14" and props["grid_cols"] == "10"
    assert props["action_order"] == "N,NE,E,SE,S,SW,W,NW"
    assert json.loads(props["training"])["episodes"] == cfg.episodes
    (inp,) = m.graph.input
    (out,) = m.graph.output
    assert inp.name == "state" and out.name == "q"
    dims = [d.dim_param or d.dim_value for d in inp.type.tensor_type.shape.dim]
    expected = [2, 3, 14, 10] if algorithm == "idql" else [3, 14, 10]
    assert isinstance(dims[0], str) and dims[1:] == expected, dims
    assert props["input_layout"] == ("per_boat" if algorithm == "idql" else "shared")
    assert props["architecture"] == result.net.architecture
    assert props["architecture"].endswith("-field") == (trunk == "field")
    assert props["observation_encoding"] == ("lakepatrol-rgb-ego" if algorithm == "idql" else "lakepatrol-rgb")

    header, inputs, outputs = golden.read(gold)
    assert header["model_sha256"] == hashlib.sha256(model.read_bytes()).hexdigest()
    assert header["count"] >= 256 + 32 and header["rollout_count"] >= 256
    assert outputs.shape[1:] == (2, 8)
    session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    got = session.run(["q"], {"state": inputs})[0]
    assert got.shape == outputs.shape
    assert np.abs(got - outputs).max() <= CLOSE_ABS
    # Greedy actions agree, except where the reference's top two Q-values
    # are closer than the tolerance.
    top2 = np.sort(outputs, axis=2)[:, :, -2:]
    ambiguous = (top2[:, :, 1] - top2[:, :, 0]) < CLOSE_ABS
    differ = got.argmax(axis=2) != outputs.argmax(axis=2)
    assert not (differ & ~ambiguous).any()
    # The boat's runtime reproduces them too: every architecture the trainer
    # can export, whether or not a shipped model uses it (the paper's dense
    # trunk no longer does).
    assert_tract_reproduces_the_golden_vectors(model)


def test_idql_for_a_single_boat_keeps_the_boat_axis_trains_and_runs_on_the_boat(tmp_path):
    # One boat's per-boat image is as long as a shared one; the boat axis
    # stays, as the per-boat contract has it for every fleet size.
    env = _env.BatchEnv(MAP, 1, 2, 0, view="per_boat")
    assert env.observe().shape == (2, 1, 3, 14, 10)
    assert _env.BatchEnv(MAP, 1, 2, 0, view="shared").observe().shape == (2, 3, 14, 10)
    cfg = tiny(tmp_path, agents=1, algorithm="idql", trunk="field", filters=8, conv_layers=2, episodes=4,
               eval_every=4, eval_episodes=4)
    result = train(cfg)
    model, _ = export_policy(result.net, tmp_path / "models", "idql_one", MAP, 1, result.summary)
    inp = onnx.load(str(model)).graph.input[0]
    assert [d.dim_value for d in inp.type.tensor_type.shape.dim][1:] == [1, 3, 14, 10]
    assert_tract_reproduces_the_golden_vectors(model)


def test_for_one_boat_idql_is_ddql_step_for_step(tmp_path):
    """The paper: "for the single agent case, IDQL and DDQL have the same
    results because in this case they are actually the same algorithm".
    With one boat the ego image is the shared image and one per-boat net
    is the central net, so the same seed trains the same weights."""
    nets, logs = {}, {}
    for algorithm in ("ddql", "idql"):
        cfg = tiny(tmp_path / algorithm, agents=1, algorithm=algorithm, trunk="field", filters=8, conv_layers=2)
        nets[algorithm] = list(train(cfg).net.state_dict().values())
        logs[algorithm] = rows_but_wall_time(Path(cfg.run_dir) / "eval.csv")
    assert len(nets["ddql"]) == len(nets["idql"])
    assert all(torch.equal(a, b) for a, b in zip(nets["ddql"], nets["idql"]))
    assert logs["ddql"] == logs["idql"] and len(logs["ddql"]) == 2


def test_dueling_q_is_value_plus_mean_free_advantage():
    net = DuelingQNet(3, 14, 10, 3, hidden=32)
    x = torch.rand(4, 3, 14, 10)
    q = net(x)
    v = net.value(net.trunk(x)).view(-1, 1)
    assert torch.allclose(q.mean(dim=2), v.expand(-1, 3), atol=1e-6)


def test_n_step_returns_sum_discounted_rewards_and_stop_at_the_episode_end():
    replay = Replay(16, (1,), 2, np.random.default_rng(0))
    acc = NStep(3, 0.5, 1, replay)
    for t in range(5):  # rewards t and 10 t for the two boats; the episode ends after step 4
        acc.add(np.array([[t]], np.float32), np.array([[t, 7 - t]]), np.array([[t, 10 * t]], np.float32),
                np.array([[t + 1]], np.float32), np.array([t == 4]))
    assert len(replay) == 5
    got = [(replay.s[i, 0], replay.r[i].tolist(), replay.s2[i, 0], replay.done[i], replay.discount[i]) for i in range(5)]
    # Three full 3-step transitions, then the two cut short by the end.
    assert got[0] == (0, [0 + 0.5 * 1 + 0.25 * 2, 10 * (0.5 * 1 + 0.25 * 2)], 3, 0.0, 0.125)
    assert got[1] == (1, [1 + 0.5 * 2 + 0.25 * 3, 10 * (1 + 0.5 * 2 + 0.25 * 3)], 4, 0.0, 0.125)
    assert got[2] == (2, [2 + 0.5 * 3 + 0.25 * 4, 10 * (2 + 0.5 * 3 + 0.25 * 4)], 5, 1.0, 0.125)
    assert got[3] == (3, [3 + 0.5 * 4, 10 * (3 + 0.5 * 4)], 5, 1.0, 0.25)
    assert got[4] == (4, [4, 40], 5, 1.0, 0.5)
    assert replay.a[0].tolist() == [0, 7] and replay.a[4].tolist() == [4, 3]
    # One-step transitions are the plain ones, discounted by gamma.
    one = Replay(4, (1,), 1, np.random.default_rng(0))
    NStep(1, 0.95, 1, one).add(np.zeros((1, 1), np.float32), np.array([[2]]), np.array([[1.5]], np.float32),
                               np.ones((1, 1), np.float32), np.array([False]))
    assert (one.r[0, 0], one.done[0], one.discount[0]) == (1.5, 0.0, np.float32(0.95))
    with pytest.raises(ValueError, match="n-step 0"):
        NStep(0, 0.95, 1, one)


def test_fractional_gradient_steps_per_environment_step(tmp_path):
    # 8 episodes of 30 steps; updates start once the memory holds 32
    # transitions (warmup), so at one per step: steps 32..240.
    full = train(tiny(tmp_path / "a")).summary["gradient_steps"]
    half = train(tiny(tmp_path / "b", grad_steps_per_env_step=0.5)).summary["gradient_steps"]
    assert full == 8 * 30 - 32 + 1
    assert half == full // 2
    with pytest.raises(ValueError, match="grad steps per env step 0"):
        train(tiny(tmp_path / "c", grad_steps_per_env_step=0.0))


def test_learning_rate_schedules_run_from_lr_to_lr_final(tmp_path):
    cfg = tiny(tmp_path, episodes=100, lr=1e-3, lr_final=1e-4)
    assert _learning_rate(cfg, 0) == _learning_rate(cfg, 100) == 1e-3  # constant: the paper
    lin = dataclasses.replace(cfg, lr_schedule="linear")
    assert [_learning_rate(lin, e) for e in (0, 50, 100)] == pytest.approx([1e-3, 5.5e-4, 1e-4])
    cos = dataclasses.replace(cfg, lr_schedule="cosine")
    assert [_learning_rate(cos, e) for e in (0, 50, 100)] == pytest.approx([1e-3, 5.5e-4, 1e-4])
    assert _learning_rate(cos, 25) > _learning_rate(lin, 25)
    with pytest.raises(ValueError, match="lr schedule 'step'"):
        train(tiny(tmp_path, lr_schedule="step"))


def test_init_from_continues_a_run_and_counts_its_training(tmp_path):
    first = train(tiny(tmp_path / "a", trunk="field", filters=4, conv_layers=2))
    checkpoint = tmp_path / "a" / "run" / "best.pt"
    cont = tiny(tmp_path / "b", trunk="field", filters=4, conv_layers=2, episodes=4, init_from=str(checkpoint))
    second = train(cont)
    # The starting net is evaluated before any step: its row is the first run's best.
    rows = list(csv.DictReader(open(Path(cont.run_dir) / "eval.csv")))
    assert rows[0]["episode"] == "0"
    assert float(rows[0]["r_mean"]) == pytest.approx(first.summary["best_eval_mean_reward"], abs=1e-4)
    s = second.summary
    assert s["episodes"] == 8 + 4
    # The memory starts empty again: updates wait for 32 transitions.
    assert s["gradient_steps"] == first.summary["gradient_steps"] + 4 * 30 - 32 + 1
    assert s["wall_time_s"] >= first.summary["wall_time_s"]
    assert s["init_from"] == first.summary
    assert s["best_eval_mean_reward"] >= first.summary["best_eval_mean_reward"]
    again = evaluate(second.net, MAP, 2, 8, cont.eval_seed, batteries=False, view="shared", mission_steps=30)
    assert again["r_mean"] == pytest.approx(s["best_eval_mean_reward"], abs=1e-4)
    # A continuation that cannot move the net (step size 0) exports the net
    # it started from, made at the first run's best episode, not at 8.
    still = train(dataclasses.replace(cont, lr=0.0, lr_final=0.0, run_dir=str(tmp_path / "still"))).summary
    assert still["best_eval_mean_reward"] == pytest.approx(first.summary["best_eval_mean_reward"], abs=1e-4)
    assert still["best_eval_episode"] == first.summary["best_eval_episode"] != 8
    # A checkpoint of another shape, or of another fleet, is refused by name.
    with pytest.raises(ValueError, match="does not fit a ddql field net for 3 boats"):
        train(dataclasses.replace(cont, agents=3, run_dir=str(tmp_path / "c")))
    with pytest.raises(ValueError, match="does not fit a ddql field net"):
        train(dataclasses.replace(cont, filters=8, run_dir=str(tmp_path / "d")))
    with pytest.raises(FileNotFoundError, match="no such checkpoint"):
        train(dataclasses.replace(cont, init_from=str(tmp_path / "none.pt"), run_dir=str(tmp_path / "e")))


def _shipped_n3(**over) -> TrainConfig:
    """A config of the shipped ``ddql_n3``'s net (``scripts/train_models.sh``),
    started from that model."""
    cfg = dict(map_dir=MAP, agents=3, algorithm="ddql", trunk="field", filters=32, conv_layers=4,
               dilations="1,2,4,1", init_from=str(REPO / "models" / "ddql_n3.onnx"), eval_episodes=4)
    cfg.update(over)
    return TrainConfig(**cfg)


def test_init_from_an_exported_policy_is_the_net_that_made_its_golden_vectors():
    """A shipped model's weights, read back from its ONNX file, give the
    Q-values PyTorch wrote into its golden file when it was exported."""
    cfg = _shipped_n3()
    net = make_net(cfg, _env.BatchEnv(MAP, 3, 1, 0).image_shape)
    summary = _initial_state(cfg, net)
    _, inputs, outputs = golden.read(REPO / "models" / "ddql_n3.golden")
    with torch.no_grad():
        q = net.eval()(torch.from_numpy(inputs.copy())).numpy()
    assert np.abs(q - outputs).max() < 1e-5
    props = {p.key: p.value for p in onnx.load(cfg.init_from).metadata_props}
    assert summary == {**json.loads(props["training"]), "map": "ypacarai_14x10"}


def test_init_from_an_exported_policy_trains_on_another_lake_and_counts_both(tmp_path):
    """The field trunk's weights do not depend on the grid: a run on the
    example lake (12×11) starts from Ypacaraí's net (14×10) and records
    which map each stage was trained on."""
    lake = str(REPO / "maps" / "trefoil_lake")
    first = train(tiny(tmp_path / "a", trunk="field", filters=4, conv_layers=2))
    model, _ = export_policy(first.net, tmp_path / "models", "small", MAP, 2, first.summary)
    cont = tiny(tmp_path / "b", map_dir=lake, trunk="field", filters=4, conv_layers=2, episodes=4,
                init_from=str(model))
    start = make_net(cont, _env.BatchEnv(lake, 2, 1, 0).image_shape)
    _initial_state(cont, start)
    for name, weight in first.net.state_dict().items():
        assert torch.equal(start.state_dict()[name], weight), name
    s = train(cont).summary
    assert (s["map"], s["init_from"]["map"]) == ("trefoil_lake", "ypacarai_14x10")
    assert s["episodes"] == 8 + 4
    assert s["init_from"] == first.summary


def test_init_from_an_exported_policy_refuses_another_net_by_name(tmp_path):
    image = _env.BatchEnv(MAP, 3, 1, 0).image_shape

    def refused(cfg: TrainConfig, error, message: str) -> None:
        with pytest.raises(error, match=message):
            _initial_state(cfg, make_net(cfg, image))

    refused(_shipped_n3(dilations=""), ValueError,
            r"trained with dilations \[1, 2, 4, 1\], this run has \[1, 1, 1, 1\]")
    refused(_shipped_n3(filters=16), ValueError, "does not fit a ddql field net for 3 boats")
    refused(_shipped_n3(init_from=str(REPO / "models" / "ddql_n4.onnx")), ValueError,
            "does not fit a ddql field net for 3 boats")
    refused(_shipped_n3(init_from=str(REPO / "models" / "ddql_n3_battery.onnx")), ValueError,
            "trained with batteries = True, this run has False")
    refused(_shipped_n3(init_from=str(REPO / "models" / "dueling_n3.onnx")), ValueError,
            "architecture = 'dueling-field', this run's net is 'ddql-field'")
    # The shipped IDQL models keep the layout of their weights from before
    # each boat's net became a one-boat FieldQNet.
    refused(_shipped_n3(algorithm="idql", agents=2, dilations="", init_from=str(REPO / "models" / "idql_n2.onnx")),
            ValueError, "no weights named 'nets.0.field.first.weight'")
    refused(_shipped_n3(init_from=str(tmp_path / "none.onnx")), FileNotFoundError, "no such model")
    (tmp_path / "bad.onnx").write_bytes(b"not a model")
    refused(_shipped_n3(init_from=str(tmp_path / "bad.onnx")), ValueError, "not an ONNX model")


def _planner_episodes(seed: int, episodes: int, samples: int, fresh: bool) -> list[float]:
    """R of the planner's episodes in a one-environment BatchEnv; ``fresh``:
    restarted once first, as the trainer does (its episodes start at k = 1)."""
    env = _env.BatchEnv(MAP, 2, 1, seed)
    if fresh:
        env.reset()
    totals = []
    while len(totals) < episodes:
        _, _, _, finished = env.step(env.plan(samples))
        totals += [f[1] for f in finished]
    return totals


def test_demonstration_episodes_are_the_rollout_planners_episodes(tmp_path):
    # The binding's planner is firmware_sim's rollout baseline, move for move.
    baseline = _env.evaluate_baseline(MAP, 2, "rollout:2", episodes=2, seed=5)
    ours = _planner_episodes(5, 2, 2, fresh=False)
    assert np.mean(ours) == pytest.approx(baseline["r_mean"], abs=1e-3)
    assert max(ours) == pytest.approx(baseline["r_max"], abs=1e-3)
    # demo_fraction 1: every training episode is the planner's.
    cfg = tiny(tmp_path, trunk="field", filters=4, conv_layers=2, episodes=3, demo_fraction=1.0, demo_samples=2,
               eval_every=100)
    train(cfg)
    rows = list(csv.DictReader(open(Path(cfg.run_dir) / "episodes.csv")))
    assert [r["demo"] for r in rows] == ["1"] * 3
    assert [float(r["reward"]) for r in rows] == pytest.approx(_planner_episodes(cfg.seed, 3, 2, fresh=True),
                                                               abs=1e-3)
    # Half: some of each, drawn from the run's seed.
    mixed = tiny(tmp_path / "m", episodes=8, demo_fraction=0.5, demo_samples=1, eval_every=100)
    train(mixed)
    flags = [r["demo"] for r in csv.DictReader(open(Path(mixed.run_dir) / "episodes.csv"))]
    assert "0" in flags and "1" in flags
    with pytest.raises(ValueError, match="demo fraction 1.5"):
        train(tiny(tmp_path / "x", demo_fraction=1.5))
    with pytest.raises(ValueError, match="samples must be at least 1"):
        _env.BatchEnv(MAP, 2, 1, 0).plan(0)


def test_a_first_move_is_worth_the_reward_the_environment_pays_for_it():
    # One step left and no failures: what boat i's move a is worth to the
    # plan is the fleet's reward for the planned joint move with boat i's
    # changed to a — paid by the environment itself, stepped afresh from
    # the same seed.
    for seed in range(3):
        env = _env.BatchEnv(MAP, 2, 1, seed, failure_probability=0.0, mission_steps=1)
        moves, values = env.plan_fleet(40, 1, values=True)
        assert values.shape == (1, 2, 8) and values.dtype == np.float32
        for i in range(2):
            for a in range(8):
                joint = moves.copy()
                joint[0, i] = a
                fresh = _env.BatchEnv(MAP, 2, 1, seed, failure_probability=0.0, mission_steps=1)
                _, rewards, _, _ = fresh.step(joint)
                assert values[0, i, a] == pytest.approx(float(rewards.sum()), abs=1e-5), (seed, i, a)
    # Asked without values, the moves alone, the same moves.
    again = _env.BatchEnv(MAP, 2, 1, 0, failure_probability=0.0, mission_steps=1)
    assert (again.plan_fleet(40, 1) == _env.BatchEnv(MAP, 2, 1, 0, failure_probability=0.0,
                                                      mission_steps=1).plan_fleet(40, 1, values=True)[0]).all()


def test_graded_margins_worked_by_hand():
    # Label 2 worth 3.0; the others 2.9 (a near tie: 0.1), 1.0 (a gap of 2,
    # capped at 0.8), 3.5 (worth more by this bound: 0) and NaN (unknown:
    # the cap). An unlabelled row (-1) gets the cap everywhere.
    values = np.array([[[2.9, 1.0, 3.0, 3.5, np.nan, 3.0, 2.5, 2.2],
                        [0.0] * 8]], np.float32)
    got = graded_margins(np.array([[2, -1]]), values, 0.8)
    np.testing.assert_allclose(got[0, 0], [0.1, 0.8, 0.0, 0.0, 0.8, 0.0, 0.5, 0.8], atol=1e-6)
    np.testing.assert_allclose(got[0, 1], [0.8] * 8)
    # As the loss's margins: boat 0's Q-values 1.0 at the label, 0.95 at a
    # near tie (margin 0.1), 0.0 elsewhere: max(0.95 + 0.1, 1.0, ...) − 1.0.
    q = torch.tensor([[[0.95, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]]])
    loss = margin_loss(q, torch.tensor([[2]]), torch.from_numpy(got[:, :1]))
    assert loss.item() == pytest.approx(0.05, abs=1e-6)
    # The fixed margin would have asked 0.95 + 0.8 − 1.0.
    assert margin_loss(q, torch.tensor([[2]]), 0.8).item() == pytest.approx(0.75, abs=1e-6)


def test_margin_loss_is_dqfd_worked_by_hand():
    # One sample, two boats, three actions. Boat 0's label is action 1:
    # max(1 + 0.8, 2, 0.5 + 0.8) - 2 = 0 (the label leads by more than
    # the margin). Boat 1's label is action 2: max(3 + 0.8, 0 + 0.8, 1) - 1 = 2.8.
    q = torch.tensor([[[1.0, 2.0, 0.5], [3.0, 0.0, 1.0]]])
    assert margin_loss(q, torch.tensor([[1, 2]]), 0.8).item() == pytest.approx((0.0 + 2.8) / 2)
    # Unlabelled boats (-1) are left out; none labelled: no loss.
    assert margin_loss(q, torch.tensor([[-1, 2]]), 0.8).item() == pytest.approx(2.8)
    assert margin_loss(q, torch.tensor([[-1, -1]]), 0.8).item() == 0.0


def test_legal_moves_are_the_moves_the_environment_does_not_punish_as_illegal():
    # One boat, no move failures: a move the binding calls illegal costs the
    # environment's illegal-move penalty (-5), a legal one earns >= 0.
    for seed in range(4):
        legal = _env.BatchEnv(MAP, 1, 1, seed, failure_probability=0.0).legal_moves()
        assert legal.shape == (1, 1, ACTIONS)
        for move in range(ACTIONS):
            env = _env.BatchEnv(MAP, 1, 1, seed, failure_probability=0.0)
            _, rewards, _, _ = env.step(np.array([[move]], dtype=np.int64))
            assert (rewards[0, 0] >= 0.0) == bool(legal[0, 0, move]), (seed, move, rewards)
            assert legal[0, 0, move] or rewards[0, 0] == pytest.approx(-5.0)


def test_legal_argmax_and_random_legal_pick_only_legal_moves():
    q = torch.tensor([[[5.0, 1.0, 3.0], [2.0, 9.0, 0.0], [1.0, 2.0, 3.0]]])
    legal = torch.tensor([[[False, True, True], [True, False, True], [False, False, False]]])
    # Best legal: 3.0 (index 2), 2.0 (index 0); no legal move: the plain argmax.
    assert legal_argmax(q, legal).squeeze(-1).tolist() == [[2, 0, 2]]
    rng = np.random.default_rng(0)
    mask = np.array([[True, False, True, False]] * 4000)
    drawn = random_legal(rng, mask)
    assert set(drawn.tolist()) == {0, 2}
    assert abs((drawn == 0).mean() - 0.5) < 0.03  # uniform among the legal ones
    assert set(random_legal(rng, np.zeros((500, 4), bool)).tolist()) == {0, 1, 2, 3}


def test_with_legal_moves_only_a_run_never_makes_an_illegal_move(tmp_path):
    # No move failures, so every illegal move would be the learner's own:
    # exploration, or the network's argmax where the conflict rule stays.
    cfg = tiny(tmp_path, trunk="field", filters=4, conv_layers=2, episodes=6, epsilon_start=1.0,
               epsilon_end=1.0, failure_probability=0.0, legal_moves=True, eval_every=100)
    train(cfg)
    rows = list(csv.DictReader(open(tmp_path / "run" / "episodes.csv")))
    assert len(rows) == 6 and all(int(r["illegal"]) == 0 for r in rows)
    # The same run exploring over all eight moves does make illegal ones.
    train(dataclasses.replace(cfg, legal_moves=False, run_dir=str(tmp_path / "all")))
    rows = list(csv.DictReader(open(tmp_path / "all" / "episodes.csv")))
    assert sum(int(r["illegal"]) for r in rows) > 0


def _fleet_planner_episodes(seed: int, episodes: int, iterations: int, carry: bool = False,
                            net: torch.nn.Module | None = None) -> list[float]:
    """R of the fleet planner's episodes in a one-environment BatchEnv (with
    `net`, its joint move through the conflict rule offered each step)."""
    env = _env.BatchEnv(MAP, 2, 1, seed)
    obs, totals = env.observe(), []
    while len(totals) < episodes:
        first = None
        if net is not None:
            with torch.no_grad():
                q = net(torch.from_numpy(obs)).numpy()
            first = env.decide(np.ascontiguousarray(q, dtype=np.float32))
        obs, _, _, finished = env.step(env.plan_fleet(iterations, 1, carry=carry, first=first))
        totals += [f[1] for f in finished]
    return totals


def test_offered_labels_are_the_boats_planner_beside_its_network(tmp_path):
    # The teacher offered the learner's move is what a boat decides with its
    # network and planner: firmware_sim's NET.onnx+planner:I, run by the
    # boat's own runtime (tract) on the exported net, episode for episode.
    cfg = tiny(tmp_path, trunk="field", filters=4, conv_layers=2, episodes=4, eval_every=100)
    result = train(cfg)
    model, _ = export_policy(result.net, tmp_path / "models", "offer", MAP, 2, result.summary)
    out = subprocess.run([firmware_sim(), "evaluate", "--map", MAP, "--agents", "2", "--policy", str(model),
                          "--planner", "40", "--episodes", "3", "--seed", "5", "--json"],
                         check=True, capture_output=True).stdout
    boat = json.loads(out)["r_mean"]
    offered = _fleet_planner_episodes(5, 3, 40, net=result.net.eval())
    assert np.mean(offered) == pytest.approx(boat, abs=1e-3)
    # And the offer does change the plan (else this test could not fail).
    assert offered != _fleet_planner_episodes(5, 3, 40)
    # Refused with a reason: a wrong shape, a code that is no move.
    env = _env.BatchEnv(MAP, 2, 2, 0)
    with pytest.raises(ValueError, match="offered moves"):
        env.plan_fleet(10, 1, first=np.zeros((2, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="not a move code"):
        env.plan_fleet(10, 1, first=np.array([[0, 9], [0, 0]], dtype=np.int64))
    # The trainer's option runs and says so; it needs planner labels.
    summary = train(dataclasses.replace(cfg, planner_labels=20, planner_labels_offer=True,
                                        run_dir=str(tmp_path / "offer"))).summary
    assert summary["hyperparameters"]["planner_labels_offer"] is True
    assert summary["gradient_steps"] > 0
    with pytest.raises(ValueError, match="planner labels offer"):
        train(tiny(tmp_path / "w", planner_labels_offer=True))


def test_planner_labels_are_the_boats_fleet_planner_and_train(tmp_path):
    # The binding's labels are firmware_sim's planner:I baseline, move for move.
    baseline = _env.evaluate_baseline(MAP, 2, "planner:40", episodes=3, seed=5)
    ours = _fleet_planner_episodes(5, 3, 40)
    assert np.mean(ours) == pytest.approx(baseline["r_mean"], abs=1e-3)
    # Two threads plan the same moves as one.
    a, b = _env.BatchEnv(MAP, 2, 5, 3), _env.BatchEnv(MAP, 2, 5, 3)
    assert (a.plan_fleet(40, 1) == b.plan_fleet(40, 2)).all()
    # The carrying teacher is firmware_sim's planner-carry:I, episode for
    # episode (its plan carried within an episode, never into the next),
    # and it does plan otherwise than the planner that starts afresh.
    carried = _env.evaluate_baseline(MAP, 2, "planner-carry:40", episodes=3, seed=5)
    ours_carried = _fleet_planner_episodes(5, 3, 40, carry=True)
    assert np.mean(ours_carried) == pytest.approx(carried["r_mean"], abs=1e-3)
    assert ours_carried != ours
    # A labelled run trains (the margin loss next to the TD loss) and says so.
    cfg = tiny(tmp_path, trunk="field", filters=4, conv_layers=2, episodes=3, planner_labels=20, eval_every=100)
    summary = train(cfg).summary
    assert summary["hyperparameters"]["planner_labels"] == 20
    assert summary["gradient_steps"] > 0
    # Labelled by the carrying teacher, too.
    summary = train(dataclasses.replace(cfg, planner_labels_carry=True, run_dir=str(tmp_path / "carry"))).summary
    assert summary["hyperparameters"]["planner_labels_carry"] is True
    assert summary["gradient_steps"] > 0
    # And with each move's margin graded by the planner's objective.
    summary = train(dataclasses.replace(cfg, graded_margin=True, run_dir=str(tmp_path / "graded"))).summary
    assert summary["hyperparameters"]["graded_margin"] is True
    assert summary["gradient_steps"] > 0
    with pytest.raises(ValueError, match="graded margin"):
        train(tiny(tmp_path / "z", graded_margin=True))
    with pytest.raises(ValueError, match="planner labels -1"):
        train(tiny(tmp_path / "x", planner_labels=-1))
    with pytest.raises(ValueError, match="planner labels carry"):
        train(tiny(tmp_path / "y", planner_labels_carry=True))
    with pytest.raises(ValueError, match="for ddql and dueling"):
        train(tiny(tmp_path / "y", algorithm="idql", planner_labels=10))


def _painted(images: torch.Tensor, cells: list[tuple[int, int]]) -> torch.Tensor:
    """``images`` with boat i painted in its colour at ``cells[i]``."""
    colours = _env.contract()["agent_colours"]
    images = images.clone()
    for i, (r, c) in enumerate(cells):
        images[:, :, r, c] = torch.tensor(colours[i])
    return images


def test_field_head_reads_each_boats_q_maps_at_its_own_cell():
    torch.manual_seed(0)
    net = FieldQNet(3, 14, 10, 3, _env.contract()["agent_colours"], filters=8, layers=3)
    # Water grays everywhere (all three channels equal), land in one row.
    gray = torch.rand(2, 1, 14, 10).expand(-1, 3, -1, -1).clone()
    gray[:, :, 0, :] = torch.tensor([0.4, 0.2, 0.2])[:, None]
    cells = [(3, 4), (3, 5), (9, 1)]
    x = _painted(gray, cells)
    q = net(x)
    maps = net.field(x)[0].view(2, 3, ACTIONS, 14, 10)
    for i, (r, c) in enumerate(cells):
        assert torch.allclose(q[:, i], maps[:, i, :, r, c], atol=1e-6)
    # A boat that is not on the image (dead: painted in the dead colour)
    # reads nothing: its Q-values are exactly zero.
    x[:, :, 9, 1] = torch.tensor([0.8, 0.3, 0.8])
    assert torch.equal(net(x)[:, 2], torch.zeros(2, ACTIONS))


def test_field_mask_is_its_defining_formula_on_any_image():
    # The graph computes the mask as 1x1 convolutions and the read-out as a
    # matrix product (cheaper in tract); it must stay the function
    # relu(1 - 4 sum_c |x_c - colour_ic|) read out as sum_hw maps * mask,
    # also on images that are no observation (the golden file's random ones).
    torch.manual_seed(1)
    colours = _env.contract()["agent_colours"]
    net = FieldQNet(3, 14, 10, 3, colours, filters=8, layers=2)
    x = torch.rand(5, 3, 14, 10) * 1.4 - 0.2
    x[:, :, 2, 2] = torch.tensor(colours[0]) + 0.05  # a partly lit mask
    maps = net.field(x)[0].view(5, 3, ACTIONS, 14, 10)
    distance = (x.unsqueeze(1) - torch.tensor(colours[:3]).view(1, 3, 3, 1, 1)).abs().sum(dim=2)
    mask = torch.relu(1.0 - 4.0 * distance)
    assert mask[:, 0, 2, 2].min() > 0.3 and mask[:, 0, 2, 2].max() < 1.0
    expected = (maps * mask.unsqueeze(2)).sum(dim=(3, 4))
    assert torch.allclose(net(x), expected, atol=1e-5)
    # The mask's operands are derived, not saved: a checkpoint holds what it held before.
    assert not any(k.startswith("mask_") for k in net.state_dict())


@pytest.mark.parametrize("dilations", [None, [1, 2, 4, 1]])
def test_field_receptive_field_is_the_sum_of_the_dilations(dilations):
    # Without the global context (zeroed here), a cell's Q-maps depend on
    # the cells within Chebyshev distance sum(dilations) of it and on no
    # other: a 3x3 convolution of dilation d reaches d cells.
    torch.manual_seed(2)
    net = FieldQNet(3, 14, 10, 1, _env.contract()["agent_colours"], filters=8, layers=4, dilations=dilations)
    with torch.no_grad():
        for context in net.field.context:
            context.weight.zero_()
            context.bias.zero_()
    reach = sum(dilations) if dilations else 4
    x = torch.rand(1, 3, 14, 10)
    base = net.field(x)[0][0, :, 0, 0]
    for r in range(14):
        for c in range(10):
            y = x.clone()
            y[0, :, r, c] += 1.0
            changed = not torch.allclose(net.field(y)[0][0, :, 0, 0], base, atol=0.0, rtol=0.0)
            assert changed == (max(r, c) <= reach), (r, c, reach)


def test_idql_field_reads_each_boats_own_net_at_the_viewer_on_its_own_ego_image():
    torch.manual_seed(3)
    viewer, other = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)  # docs/environment.md, the ego view
    net = IndependentFieldQNets(3, 14, 10, 3, viewer, filters=8, layers=2)
    gray = torch.rand(2, 1, 14, 10).expand(-1, 3, -1, -1)
    cells = [(3, 4), (3, 5), (9, 1)]
    ego = []
    for i in range(3):
        image = gray.clone()
        for j, (r, c) in enumerate(cells):
            image[:, :, r, c] = torch.tensor(viewer if j == i else other)
        ego.append(image)
    x = torch.stack(ego, dim=1)  # [2, boats, 3, 14, 10]
    q = net(x)
    assert q.shape == (2, 3, ACTIONS)
    for i, (r, c) in enumerate(cells):
        maps = net.nets[i].field(x[:, i])[0]
        assert torch.allclose(q[:, i], maps[:, :, r, c], atol=1e-6)
    # Independent: boat 0's Q-values depend on its own image only.
    y = x.clone()
    y[:, 1:] = torch.rand_like(y[:, 1:])
    assert torch.equal(net(y)[:, 0], q[:, 0])
    # A dead viewer (painted in the dead colour) reads nothing.
    x[:, 2, :, 9, 1] = torch.tensor([0.8, 0.3, 0.8])
    assert torch.equal(net(x)[:, 2], torch.zeros(2, ACTIONS))


def test_dueling_field_q_is_value_plus_mean_free_advantage():
    net = FieldQNet(3, 14, 10, 2, _env.contract()["agent_colours"], filters=8, layers=2, dueling=True)
    x = _painted(torch.rand(4, 1, 14, 10).expand(-1, 3, -1, -1), [(5, 5), (6, 2)])
    v = net.value(net.field(x)[1]).view(-1, 1)
    assert torch.allclose(net(x).mean(dim=2), v.expand(-1, 2), atol=1e-6)


def test_trunk_choice_is_checked(tmp_path):
    with pytest.raises(ValueError, match="trunk 'wide'"):
        make_net(tiny(tmp_path, trunk="wide"), (3, 14, 10))
    with pytest.raises(ValueError, match="conv layers 0"):
        make_net(tiny(tmp_path, trunk="field", conv_layers=0), (3, 14, 10))
    with pytest.raises(ValueError, match=r"dilations \[1, 2\]: expected 4 \(one per conv layer\)"):
        make_net(tiny(tmp_path, trunk="field", conv_layers=4, dilations="1,2"), (3, 14, 10))
    with pytest.raises(ValueError, match="dilations '1,x': expected whole numbers"):
        make_net(tiny(tmp_path, trunk="field", conv_layers=2, dilations="1,x"), (3, 14, 10))
    with pytest.raises(ValueError, match="dilations '1,2': for the 'field' trunk"):
        make_net(tiny(tmp_path, trunk="dense", dilations="1,2"), (3, 14, 10))


def test_binding_passes_evaluation_arguments_through_to_firmware_sim(tmp_path):
    # Plumbing: both sides run firmware_sim's evaluation; this checks that the
    # binding hands map, fleet, policy, episodes and seed through unchanged.
    py = _env.evaluate_baseline(MAP, 3, "lawnmower", episodes=10, seed=2)
    out = subprocess.run([firmware_sim(), "evaluate", "--map", MAP, "--agents", "3", "--policy", "lawnmower",
                          "--episodes", "10", "--seed", "2", "--json"], check=True, capture_output=True).stdout
    rust = json.loads(out)
    assert py["r_mean"] == pytest.approx(rust["r_mean"], abs=1e-6)
    assert py["mu_mean"] == pytest.approx(rust["mu_mean"], abs=1e-6)


def _write_run(run: Path, algorithm: str, agents: int, rows: list[tuple[float, int, float]]) -> Path:
    run.mkdir(parents=True)
    (run / "config.json").write_text(json.dumps({"algorithm": algorithm, "agents": agents}))
    with open(run / "eval.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["r_mean", "episode", "wall_s", "env_steps", "gradient_steps", "network_updates"])
        for k, (wall, updates, r) in enumerate(rows):
            w.writerow([r, 250 * (k + 1), wall, 0, 0, updates])
    return run


def test_training_speed_is_the_first_evaluation_at_95_percent_of_the_final_mean(tmp_path):
    from trainer_export.curves import Curve, summarise
    # Worked by hand: the last three evaluations average (30 + 33 + 36) / 3 = 33,
    # 95 % of it is 31.35; the first evaluation at or above it is the fourth
    # (31.5, at 400 s and 4000 steps; the third's 31.0 falls short).
    ddql = _write_run(tmp_path / "ddql", "ddql", 3, [(100, 1000, 20.0), (200, 2000, 25.0), (300, 3000, 31.0),
                                                    (400, 4000, 31.5), (500, 5000, 30.0), (600, 6000, 33.0),
                                                    (700, 7000, 36.0)])
    # IDQL (3 boats: three network updates a gradient step): final (18 + 20 +
    # 22) / 3 = 20, 95 % = 19; reached at the third evaluation (19.0).
    idql = _write_run(tmp_path / "idql", "idql", 3, [(500, 3000, 10.0), (1000, 6000, 15.0), (1500, 9000, 19.0),
                                                    (2000, 12000, 18.0), (2500, 15000, 20.0), (3000, 18000, 22.0)])
    rows = summarise([Curve.read(ddql), Curve.read(idql)])
    assert rows[0]["final_r"] == 33.0 and rows[0]["wall_s_to_95"] == 400 and rows[0]["updates_to_95"] == 4000
    assert rows[1]["final_r"] == 20.0 and rows[1]["wall_s_to_95"] == 1500 and rows[1]["updates_to_95"] == 9000
    assert rows[1]["wall_ratio_to_ddql"] == 3.75 and rows[1]["updates_ratio_to_ddql"] == 2.25
    assert "wall_ratio_to_ddql" not in rows[0]


def test_curves_refuses_a_run_without_its_files_naming_it(tmp_path):
    from trainer_export.cli import main
    (tmp_path / "half").mkdir()
    (tmp_path / "half" / "config.json").write_text("{}")
    assert main(["curves", str(tmp_path / "half")]) == 2
    old = _write_run(tmp_path / "old", "ddql", 2, [(1, 1, 1.0)])
    (old / "eval.csv").write_text("r_mean,episode,wall_s\n1,250,1\n")
    assert main(["curves", str(old)]) == 2


def test_evaluations_record_environment_steps_and_one_update_per_boat_network_for_idql(tmp_path):
    for algorithm, per_step in (("ddql", 1), ("idql", 2)):
        cfg = tiny(tmp_path / algorithm, algorithm=algorithm, trunk="field", filters=4, conv_layers=2, episodes=4,
                   eval_every=2, warmup=32)
        result = train(cfg)
        rows = list(csv.DictReader(open(Path(cfg.run_dir) / "eval.csv")))
        # Every episode is 30 steps of one environment.
        assert [int(r["env_steps"]) for r in rows] == [60, 120]
        # One gradient step per environment step once 32 transitions are in memory.
        assert [int(r["gradient_steps"]) for r in rows] == [60 - 31, 120 - 31]
        assert [int(r["network_updates"]) for r in rows] == [per_step * (60 - 31), per_step * (120 - 31)]
        assert result.summary["env_steps"] == 120 and result.summary["network_updates"] == per_step * 89


def test_kept_checkpoints_are_the_nets_each_evaluation_scored_and_export_with_their_counters(tmp_path, capsys):
    from trainer_export.cli import main
    cfg = tiny(tmp_path, trunk="field", filters=4, conv_layers=2, episodes=8, eval_every=4, keep_checkpoints=True)
    train(cfg)
    run = Path(cfg.run_dir)
    rows = list(csv.DictReader(open(run / "eval.csv")))
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == [
        "episode_4.json", "episode_4.pt", "episode_8.json", "episode_8.pt"]
    net = make_net(cfg, (3, 14, 10))
    for row in rows:
        e = int(row["episode"])
        # The kept weights score again what the run logged for them.
        net.load_state_dict(torch.load(run / "checkpoints" / f"episode_{e}.pt", weights_only=True))
        again = evaluate(net, MAP, cfg.agents, cfg.eval_episodes, cfg.eval_seed)
        assert again["r_mean"] == pytest.approx(float(row["r_mean"]), abs=1e-9)
        counters = json.loads((run / "checkpoints" / f"episode_{e}.json").read_text())
        assert counters["episodes"] == e and counters["gradient_steps"] == int(row["gradient_steps"])
        assert counters["wall_time_s"] == pytest.approx(float(row["wall_s"]), abs=0.05)
    # Exported at episode 4: the model says so and runs that net.
    assert main(["export", "--run-dir", str(run), "--out", str(tmp_path / "out"), "--name", "e4",
                 "--episode", "4"]) == 0
    model = tmp_path / "out" / "e4.onnx"
    props = {p.key: p.value for p in onnx.load(str(model)).metadata_props}
    training = json.loads(props["training"])
    assert training["episodes"] == 4 and training["checkpoint_episode"] == 4
    assert training["gradient_steps"] == int(rows[0]["gradient_steps"])
    net.load_state_dict(torch.load(run / "checkpoints" / "episode_4.pt", weights_only=True))
    x = torch.from_numpy(_env.BatchEnv(MAP, 2, 1, 3).observe().copy()).float()
    q_ort = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"]).run(["q"], {"state": x.numpy()})[0]
    assert np.allclose(q_ort, net(x).detach().numpy(), atol=1e-5)
    # An evaluation that kept nothing is refused, naming what was kept
    # (a stray file beside the checkpoints is not one of them).
    (run / "checkpoints" / "episode_x.pt").write_bytes(b"")
    capsys.readouterr()
    assert main(["export", "--run-dir", str(run), "--out", str(tmp_path / "out"), "--name", "e5",
                 "--episode", "5"]) == 2
    assert "no checkpoint of episode 5 (kept: [4, 8])" in capsys.readouterr().err
    # A second run into the same folder would mix its checkpoints with these.
    with pytest.raises(ValueError, match="holds an earlier run's"):
        train(cfg)
