"""How closely a network follows its planner teacher: the agreement and its
value gaps worked by hand, the labelled states checked against the binding
played step by step, the fit against a target it can learn, and the two
report commands end to end."""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from trainer_export import _env
from trainer_export.cli import _load_run, main
from trainer_export.evaluate import evaluate
from trainer_export.export import export_policy
from trainer_export.imitation import (Labelled, agreement, collect, fit, fresh_net, greedy_agreement, report,
                                     with_planes)
from trainer_export.train import TrainConfig, make_net, train

REPO = Path(__file__).resolve().parents[2]
MAP = str(REPO / "maps" / "ypacarai_14x10")


def small_cfg(tmp_path: Path, **over) -> TrainConfig:
    cfg = dict(map_dir=MAP, agents=2, episodes=3, trunk="field", filters=4, conv_layers=2, memory=500,
               eval_every=100, eval_episodes=4, target_sync_episodes=4, threads=1, progress=False,
               run_dir=str(tmp_path / "run"))
    cfg.update(over)
    return TrainConfig(**cfg)


def test_agreement_counts_labelled_pairs_only():
    moves = np.array([[1, 2], [3, 8], [0, 6]])
    labels = np.array([[1, -1], [0, 8], [0, 5]])
    # Labelled: (0,0) agree, (1,0) no, (1,1) agree (both stay), (2,0) agree, (2,1) no.
    assert agreement(moves, labels) == pytest.approx(3 / 5)
    assert np.isnan(agreement(moves, np.full((3, 2), -1)))


def test_report_gaps_worked_by_hand():
    values = np.full((2, 2, 8), np.nan, np.float32)
    values[0, 1, 4], values[0, 1, 5] = 3.0, 2.4  # boat 1 took 5, worth 0.6 less than the label 4
    values[1, 0, 1], values[1, 0, 7] = 1.0, 0.9  # boat 0 took 7, worth 0.1 less than the label 1
    data = Labelled(np.zeros((2, 3, 2, 2), np.float32), np.array([[2, 5], [7, 3]]), np.array([[2, 4], [1, 3]]),
                    values, np.array([0, 1]), np.zeros((2, 2, 2, 2), np.float32))
    row = report(data, np.array([[2, 4], [1, -1]]))
    assert row["states"] == 2 and row["labelled"] == 4
    assert row["net_vs_teacher"] == pytest.approx(0.5)
    assert row["gap_median"] == pytest.approx(0.35, abs=1e-6)
    assert row["gap_mean"] == pytest.approx(0.35, abs=1e-6)
    assert row["gap_over_0.5"] == pytest.approx(0.5)
    # The longer teacher labels three of the pairs, all as the teacher did.
    assert row["teacher_vs_longer"] == 1.0
    assert row["net_vs_longer"] == pytest.approx(1 / 3)


def test_collect_is_the_boats_decision_and_its_teacher_step_by_step(tmp_path):
    cfg = small_cfg(tmp_path)
    torch.manual_seed(3)
    net = make_net(cfg, (3, *[_env.map_info(MAP)[k] for k in ("rows", "cols")]))
    data, far = collect(net, MAP, 2, 3, 7, 30, longer=30)
    steps = 30
    assert data.obs.shape[0] == 3 * steps and data.moves.shape == (3 * steps, 2)
    np.testing.assert_array_equal(data.steps, np.repeat(np.arange(steps), 3))
    # The same episodes again, played here: each state's moves are the
    # net's through the conflict rule, and its labels the planner's
    # offered them.
    env = _env.BatchEnv(MAP, 2, 3, 7)
    obs = env.observe()
    for t in range(steps):
        rows = slice(3 * t, 3 * t + 3)
        np.testing.assert_array_equal(data.obs[rows], obs)
        np.testing.assert_array_equal(data.fields[rows], env.fields())
        with torch.no_grad():
            q = net(torch.from_numpy(obs)).numpy()
        moves = env.decide(np.ascontiguousarray(q, dtype=np.float32))
        np.testing.assert_array_equal(data.moves[rows], moves)
        labels = env.plan_fleet(30, 1, first=moves)
        np.testing.assert_array_equal(data.labels[rows], np.where(labels == 8, -1, labels))
        obs, _, _, _ = env.step(np.where(moves == 8, q.argmax(axis=2), moves).astype(np.int64))
    # The fields are what the image's gray holds as one product: on water
    # not under a boat, gray = 1 - idleness * importance.
    gray = 1.0 - data.fields[:, 0] * data.fields[:, 1]
    land = np.all(data.obs == np.array([0.4, 0.2, 0.2], np.float32)[None, :, None, None], axis=1)
    boat = ~np.all(data.obs == data.obs[:, :1], axis=1)  # a coloured cell
    water = ~land & ~boat
    np.testing.assert_allclose(data.obs[:, 0][water], gray[water], atol=1e-6)
    assert np.all(data.fields[:, 0][land] == 0.0) and np.all(data.fields[:, 1][land] == 0.0)
    assert 0.0 < data.fields[:, 1][water].max() <= 1.0 and data.fields[:, 0][water].max() == 1.0
    # The planner is deterministic: the same budget, offered the same
    # move, plans the same.
    assert report(data, far)["teacher_vs_longer"] == 1.0
    with pytest.raises(ValueError, match="epsilon 1.5"):
        collect(net, MAP, 2, 1, 7, 30, epsilon=1.5)


def test_fit_learns_a_target_it_can_represent(tmp_path):
    # Real states (the field trunk reads each boat's head at its painted
    # cell), each boat's label a constant of its own (boat 0: move 3,
    # boat 1: move 5): the fit must reach all of it, on states it has not
    # seen too.
    cfg = small_cfg(tmp_path)
    torch.manual_seed(0)
    player = make_net(cfg, (3, _env.map_info(MAP)["rows"], _env.map_info(MAP)["cols"]))

    def states(episodes, seed):
        data, _ = collect(player, MAP, 2, episodes, seed, 5, epsilon=0.5)
        return dataclasses.replace(data, labels=np.tile([3, 5], (len(data.obs), 1)))

    logged = []
    net = fit(fresh_net(cfg, 4, 2, ""), states(4, 1), states(2, 2), epochs=4, lr=1e-2, batch=16,
              log=logged.append)
    assert [row["epoch"] for row in logged] == [0, 1, 2, 3, 4]
    assert logged[-1]["held_out"] == 1.0 and greedy_agreement(net, states(1, 3)) == 1.0
    # A copy of the playing net fitted; the player is left as it was.
    before = [p.detach().clone() for p in player.parameters()]
    tuned = fit(copy.deepcopy(player), states(4, 1), states(2, 2), epochs=4, lr=1e-2, batch=16, log=lambda _: None)
    assert greedy_agreement(tuned, states(1, 3)) == 1.0
    assert all(torch.equal(a, b) for a, b in zip(before, player.parameters()))
    with pytest.raises(ValueError, match="epochs 0"):
        fit(net, states(1, 1), states(1, 2), epochs=0)


def test_the_step_plane_carries_the_mission_step(tmp_path):
    obs = np.zeros((2, 3, 2, 2), np.float32)
    planes = with_planes(obs, np.array([3, 15]), 30)
    assert planes.shape == (2, 4, 2, 2)
    np.testing.assert_array_equal(planes[:, :3], obs)
    np.testing.assert_allclose(planes[:, 3], [np.full((2, 2), 0.1), np.full((2, 2), 0.5)])
    fields = np.arange(16, dtype=np.float32).reshape(2, 2, 2, 2)
    both = with_planes(obs, np.array([3, 15]), 30, fields)
    assert both.shape == (2, 6, 2, 2)
    np.testing.assert_array_equal(both[:, :4], planes)
    np.testing.assert_array_equal(both[:, 4:], fields)
    np.testing.assert_array_equal(with_planes(obs, fields=fields)[:, 3:], fields)
    # Labels that change with the step alone (move 3 in the mission's
    # first ten steps, move 5 in its last ten, none between): the
    # step-plane net fits them all, on episodes it has not seen too.
    cfg = small_cfg(tmp_path)
    torch.manual_seed(0)
    player = make_net(cfg, (3, _env.map_info(MAP)["rows"], _env.map_info(MAP)["cols"]))

    def states(episodes, seed):
        data, _ = collect(player, MAP, 2, episodes, seed, 5, epsilon=0.5)
        labels = np.select([data.steps[:, None] < 10, data.steps[:, None] >= 20], [3, 5], -1).repeat(2, axis=1)
        return dataclasses.replace(data, obs=with_planes(data.obs, data.steps, 30), labels=labels)

    net = fit(fresh_net(cfg, 8, 2, "", more_planes=1), states(4, 1), states(2, 2), epochs=10, lr=1e-2, batch=16,
              log=lambda _: None)
    assert greedy_agreement(net, states(2, 3)) == 1.0
    # The same net without the plane cannot tell the steps apart.
    plain = [dataclasses.replace(d, obs=d.obs[:, :3]) for d in (states(4, 1), states(2, 2), states(2, 3))]
    net = fit(fresh_net(cfg, 8, 2, ""), plain[0], plain[1], epochs=10, lr=1e-2, batch=16, log=lambda _: None)
    assert greedy_agreement(net, plain[2]) < 0.9


def test_agreement_and_imitate_commands(tmp_path, capsys):
    cfg = small_cfg(tmp_path)
    train(cfg)
    capsys.readouterr()
    assert main(["agreement", "--run-dir", cfg.run_dir, "--episodes", "2", "--iterations", "20", "--longer", "20",
                 "--threads", "1"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["agents"] == 2 and row["states"] == 60 and row["teacher_vs_longer"] == 1.0
    assert 0.0 <= row["net_vs_teacher"] <= 1.0
    assert main(["imitate", "--run-dir", cfg.run_dir, "--episodes", "2", "--held-out-episodes", "1",
                 "--iterations", "20", "--filters", "4", "--conv-layers", "2", "--dilations", "", "--epochs", "2",
                 "--eval-episodes", "2", "--threads", "1"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert lines[0]["states"] == 60 and lines[0]["held_out_states"] == 30
    assert [x["epoch"] for x in lines[1:4]] == [0, 1, 2]
    assert lines[4]["eval_episodes"] == 2 and "fitted_r_mean" in lines[4]
    # The step-plane net is played with its plane, and cannot be the
    # playing net.
    assert main(["imitate", "--run-dir", cfg.run_dir, "--episodes", "1", "--held-out-episodes", "1",
                 "--iterations", "20", "--filters", "4", "--conv-layers", "2", "--dilations", "", "--epochs", "1",
                 "--eval-episodes", "2", "--threads", "1", "--step-plane"]) == 0
    assert "fitted_r_mean" in capsys.readouterr().out.splitlines()[-1]
    # So is the field-plane net, with the step too: 3 + 1 + 2 planes in.
    assert main(["imitate", "--run-dir", cfg.run_dir, "--episodes", "1", "--held-out-episodes", "1",
                 "--iterations", "20", "--filters", "4", "--conv-layers", "2", "--dilations", "", "--epochs", "1",
                 "--eval-episodes", "2", "--threads", "1", "--step-plane", "--field-planes"]) == 0
    last = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert last["parameters"] == (6 * 4 * 9 + 4) + (4 * 4 * 9 + 4) + (4 * 4 + 4) + (4 * 16 + 16)
    assert main(["imitate", "--run-dir", cfg.run_dir, "--from-playing", "--step-plane"]) == 2
    assert "--step-plane" in capsys.readouterr().err
    assert main(["imitate", "--run-dir", cfg.run_dir, "--from-playing", "--field-planes"]) == 2
    # A battery-aware run is refused with one line (its teacher plans
    # without batteries).
    batteries = dataclasses.replace(cfg, batteries=True, run_dir=str(tmp_path / "batteries"))
    train(batteries)
    assert main(["agreement", "--run-dir", batteries.run_dir, "--episodes", "1"]) == 2
    assert "battery-aware" in capsys.readouterr().err


def test_imitate_writes_a_run_that_training_continues(tmp_path, capsys):
    cfg = small_cfg(tmp_path)
    train(cfg)
    _, net, summary = _load_run(cfg.run_dir)
    onnx_path = export_policy(net, str(tmp_path / "models"), "small", MAP, 2, summary)[0]
    capsys.readouterr()
    out = tmp_path / "fit"
    # Played by the exported model (ONNX Runtime), fitted to a trunk of
    # its own (6 filters, dilations 1,2: not the playing net's), saved.
    assert main(["imitate", "--model", str(onnx_path), "--episodes", "1", "--held-out-episodes", "1",
                 "--iterations", "20", "--filters", "6", "--conv-layers", "2", "--dilations", "1,2", "--epochs", "1",
                 "--eval-episodes", "2", "--threads", "1", "--run-out", str(out)]) == 0
    last = json.loads(capsys.readouterr().out.splitlines()[-1])
    written = json.loads((out / "summary.json").read_text())
    assert written["fitted_to_labels"]["played_by"] == str(onnx_path)
    assert written["fitted_to_labels"]["states"] == 30 and written["episodes"] == 0
    assert written["best_eval_mean_reward"] == pytest.approx(last["fitted_r_mean"], abs=1e-4)
    # The run reads back as the net that was fitted: the same weights and
    # the same evaluation, on the same episodes.
    fit_cfg, fitted, _ = _load_run(str(out))
    assert (fit_cfg.filters, fit_cfg.conv_layers, fit_cfg.dilations) == (6, 2, "1,2")
    assert evaluate(fitted, MAP, 2, 2, 1)["r_mean"] == pytest.approx(last["fitted_r_mean"], abs=1e-9)
    # Training starts from it, and counts it as the stage before.
    more = dataclasses.replace(cfg, filters=6, dilations="1,2", init_from=str(out / "best.pt"),
                               run_dir=str(tmp_path / "more"), episodes=2)
    assert train(more).summary["init_from"]["fitted_to_labels"]["played_by"] == str(onnx_path)
    # A run of other dilations is refused by name.
    with pytest.raises(ValueError, match="dilations"):
        train(dataclasses.replace(more, dilations="1,1", run_dir=str(tmp_path / "other")))
    # The exported model cannot be fitted further as a copy.
    assert main(["imitate", "--model", str(onnx_path), "--from-playing"]) == 2
    assert "--from-playing with --model" in capsys.readouterr().err
    # A fit fed more planes is never written as a run.
    assert main(["imitate", "--model", str(onnx_path), "--step-plane", "--run-out", str(tmp_path / "x")]) == 2
    assert "--run-out" in capsys.readouterr().err and not (tmp_path / "x").exists()
