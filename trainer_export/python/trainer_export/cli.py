"""``python -m trainer_export train|export|evaluate|table|curves|agreement|imitate``.

``train`` takes every field of :class:`TrainConfig` as a flag
(``--batch-size 64``, ``--no-batteries``…) and, with ``--export DIR``, writes
the ONNX model and its golden vectors when done. ``export`` re-exports the
best network of a finished run. ``evaluate`` prints a run's Table-3 row.
``curves`` measures the training speed of finished runs. ``agreement``
measures how often a network's moves are its planner teacher's;
``imitate`` fits a network to that teacher's labels.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import re
import sys
import time
from pathlib import Path

import numpy as np
import torch

from .curves import Curve, plot, summarise
from .evaluate import OnnxPolicy, evaluate
from .export import export_policy
from .imitation import collect, fit, fresh_net, report, save_run, with_planes
from .train import TrainConfig, make_net, train
from . import _env


def _add_config_flags(p: argparse.ArgumentParser) -> None:
    for f in dataclasses.fields(TrainConfig):
        flag = "--" + f.name.replace("_", "-")
        if f.type in ("bool", bool):
            p.add_argument(flag, action=argparse.BooleanOptionalAction, default=f.default)
        elif f.default is dataclasses.MISSING:
            p.add_argument(flag, required=True, type=str)
        else:
            kind = type(f.default)
            p.add_argument(flag, type=kind, default=f.default, help=f"default {f.default}")


def _config(ns: argparse.Namespace) -> TrainConfig:
    return TrainConfig(**{f.name: getattr(ns, f.name) for f in dataclasses.fields(TrainConfig)})


def _run_config(run_dir: str) -> TrainConfig:
    """The config a run was trained (or fitted) with, from its ``config.json``."""
    return TrainConfig(**json.loads((Path(run_dir) / "config.json").read_text()))


def _load_run(run_dir: str, episode: int | None = None) -> tuple[TrainConfig, torch.nn.Module, dict]:
    """A finished run's config, net and summary: its best net, or with
    ``episode`` the net it kept at that evaluation (``--keep-checkpoints``),
    the summary's counters then those of that point."""
    run = Path(run_dir)
    cfg = _run_config(run_dir)
    info = _env.map_info(cfg.map_dir)
    net = make_net(cfg, (3, info["rows"], info["cols"]))
    summary = json.loads((run / "summary.json").read_text())
    weights = run / "best.pt"
    if episode is not None:
        weights = run / "checkpoints" / f"episode_{episode}.pt"
        if not weights.exists():
            kept = sorted(int(m[1]) for p in (run / "checkpoints").glob("episode_*.pt")
                          if (m := re.fullmatch(r"episode_(\d+)", p.stem)))
            raise FileNotFoundError(f"{weights}: no checkpoint of episode {episode} (kept: {kept or 'none'})")
        counters = json.loads(weights.with_suffix(".json").read_text())
        summary = {**summary, **counters, "checkpoint_episode": episode}
    net.load_state_dict(torch.load(weights, weights_only=True))
    return cfg, net, summary


def _policy(ns: argparse.Namespace):
    """The net of ``--run-dir`` or ``--model`` and how it is played: (net,
    map folder, agents, view, mission steps, batteries: ``--batteries`` if
    the command has it and it is given, else as trained)."""
    given = getattr(ns, "batteries", None)
    if ns.model:
        net = OnnxPolicy(ns.model)
        p = net.props
        training = json.loads(p["training"])
        map_dir = ns.map_dir or net.repo_map_dir()
        agents, view, steps = int(p["agents"]), p["input_layout"], int(p["max_idleness"])
        batteries = training.get("batteries", False) if given is None else given
    else:
        cfg, net, _ = _load_run(ns.run_dir)
        map_dir, agents, view, steps = cfg.map_dir, cfg.agents, cfg.view, cfg.mission_steps
        batteries = cfg.batteries if given is None else given
    return net, map_dir, agents, view, steps, batteries


def _add_policy_flags(p: argparse.ArgumentParser) -> None:
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--run-dir")
    src.add_argument("--model", help="an exported .onnx, run by ONNX Runtime")
    p.add_argument("--map-dir", help="with --model: the map folder (default maps/<map_name> of the model)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m trainer_export", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train one policy")
    _add_config_flags(t)
    t.add_argument("--export", help="write NAME.onnx and NAME.golden into this folder when done")
    t.add_argument("--name", help="file name of the exported model (default: the run folder's name)")
    e = sub.add_parser("export", help="export the best network of a finished run")
    e.add_argument("--run-dir", required=True)
    e.add_argument("--out", required=True)
    e.add_argument("--name", required=True)
    e.add_argument("--episode", type=int,
                   help="the net kept at this evaluation (a run trained with --keep-checkpoints), not the best")
    v = sub.add_parser("evaluate", help="100 greedy episodes of a run or an exported model, Table-3 row as JSON")
    _add_policy_flags(v)
    v.add_argument("--batteries", action=argparse.BooleanOptionalAction, default=None,
                   help="default: as trained")
    v.add_argument("--episodes", type=int, default=100)
    v.add_argument("--seed", type=int, default=0)
    tb = sub.add_parser("table", help="Table-3 rows (Markdown) of exported models, 100 episodes at seed 0")
    tb.add_argument("models", nargs="+")
    tb.add_argument("--episodes", type=int, default=100)
    tb.add_argument("--seed", type=int, default=0)
    tb.add_argument("--batteries", action=argparse.BooleanOptionalAction, default=None,
                    help="default: as trained")
    cv = sub.add_parser("curves", help="training speed of finished runs: learning curves against wall time and "
                                       "optimisation steps, and the time to 95 %% of the final R̄")
    cv.add_argument("runs", nargs="+", help="run folders")
    cv.add_argument("--plot", help="write the two-panel figure (PNG) here")
    ag = sub.add_parser("agreement", help="how often a network's moves (through the conflict rule) are the planner's "
                                         "offered them, on the states it visits; JSON")
    _add_policy_flags(ag)
    ag.add_argument("--episodes", type=int, default=150)
    ag.add_argument("--seed", type=int, default=200)
    ag.add_argument("--iterations", type=int, default=1000, help="the teacher's budget")
    ag.add_argument("--longer", type=int, default=3000, help="a second teacher's budget, to compare (0: none)")
    ag.add_argument("--threads", type=int, default=2)
    im = sub.add_parser("imitate", help="label the states a run's network visits with its planner teacher, then fit "
                                        "a fresh network of the given trunk to the labels by cross-entropy; JSON lines")
    _add_policy_flags(im)  # the network that plays, whose map and fleet are used
    im.add_argument("--episodes", type=int, default=1000, help="labelled episodes to fit on")
    im.add_argument("--seed", type=int, default=100)
    im.add_argument("--epsilon", type=float, default=0.1, help="share of random legal moves while labelling")
    im.add_argument("--held-out-episodes", type=int, default=150)
    im.add_argument("--held-out-seed", type=int, default=200)
    im.add_argument("--iterations", type=int, default=1000, help="the teacher's budget")
    im.add_argument("--from-playing", action="store_true",
                    help="fit the playing network itself (a copy), not a fresh one of the trunk below")
    im.add_argument("--step-plane", action="store_true",
                    help="feed the fresh network the mission step as one more plane (a diagnostic net, never exported)")
    im.add_argument("--field-planes", action="store_true",
                    help="feed the fresh network the idleness and the importance as two more planes, apart (a "
                         "diagnostic net, never exported)")
    im.add_argument("--filters", type=int, default=16)
    im.add_argument("--conv-layers", type=int, default=5)
    im.add_argument("--dilations", default="1,2,4,2,1")
    im.add_argument("--epochs", type=int, default=12)
    im.add_argument("--lr", type=float, default=1e-3)
    im.add_argument("--eval-episodes", type=int, default=300, help="then the fitted net's R̄ on these episodes")
    im.add_argument("--eval-seed", type=int, default=1)
    im.add_argument("--threads", type=int, default=2)
    im.add_argument("--run-out", help="also write the fitted net here as a run (best.pt, summary.json, "
                                      "config.json), which train --init-from and export read")
    ns = parser.parse_args(argv)
    try:
        if ns.command == "train":
            cfg = _config(ns)
            result = train(cfg)
            print(json.dumps(result.summary))
            if ns.export:
                name = ns.name or Path(cfg.run_dir).name
                paths = export_policy(result.net, ns.export, name, cfg.map_dir, cfg.agents, result.summary,
                                      batteries=cfg.batteries, mission_steps=cfg.mission_steps, seed=cfg.seed)
                print("wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)
        elif ns.command == "export":
            cfg, net, summary = _load_run(ns.run_dir, ns.episode)
            paths = export_policy(net, ns.out, ns.name, cfg.map_dir, cfg.agents, summary,
                                  batteries=cfg.batteries, mission_steps=cfg.mission_steps, seed=cfg.seed)
            print("wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)
        elif ns.command == "evaluate":
            net, map_dir, agents, view, steps, batteries = _policy(ns)
            row = evaluate(net, map_dir, agents, ns.episodes, ns.seed, batteries=batteries, view=view,
                           mission_steps=steps)
            row.update(batteries=batteries, agents=agents)
            print(json.dumps(row))
        elif ns.command == "agreement":
            net, map_dir, agents, view, steps, batteries = _policy(ns)
            if batteries:
                raise ValueError(f"{ns.model or ns.run_dir}: a battery-aware network; expected one trained "
                                 f"without batteries (the teacher plans without them)")
            torch.set_num_threads(ns.threads)
            data, far = collect(net, map_dir, agents, ns.episodes, ns.seed, ns.iterations, ns.threads,
                                longer=ns.longer, view=view, mission_steps=steps)
            print(json.dumps({"agents": agents, "episodes": ns.episodes, "seed": ns.seed,
                              "iterations": ns.iterations, "longer": ns.longer, **report(data, far)}))
        elif ns.command == "imitate":
            net, map_dir, agents, view, steps, batteries = _policy(ns)
            source = ns.model or ns.run_dir
            if batteries or view != "shared":
                raise ValueError(f"{source}: batteries {batteries}, view {view!r}; expected a network trained "
                                 f"without batteries on the shared view")
            if ns.from_playing and (ns.step_plane or ns.field_planes):
                raise ValueError("imitate: --from-playing with --step-plane or --field-planes: expected one (the "
                                 "playing net has no more planes)")
            if ns.from_playing and ns.model:
                raise ValueError("imitate: --from-playing with --model: expected --run-dir (the copy fitted is "
                                 "a PyTorch net; an exported model runs in ONNX Runtime)")
            if ns.run_out and (ns.step_plane or ns.field_planes):
                raise ValueError("imitate: --run-out with --step-plane or --field-planes: expected neither (a "
                                 "net fed more planes is a diagnostic, never trained on or exported)")
            evaluated = dict(threads=ns.threads, eval_episodes=ns.eval_episodes, eval_seed=ns.eval_seed)
            if ns.from_playing:  # the copy keeps the playing net's trunk
                cfg = dataclasses.replace(_run_config(ns.run_dir), **evaluated)
            else:
                cfg = TrainConfig(map_dir=map_dir, agents=agents, algorithm="ddql", mission_steps=steps,
                                  trunk="field", filters=ns.filters, conv_layers=ns.conv_layers,
                                  dilations=ns.dilations, **evaluated)
            start_s = time.monotonic()
            torch.set_num_threads(ns.threads)
            play = dict(threads=ns.threads, mission_steps=cfg.mission_steps)
            train_set, _ = collect(net, cfg.map_dir, cfg.agents, ns.episodes, ns.seed, ns.iterations,
                                   epsilon=ns.epsilon, **play)
            held_out, _ = collect(net, cfg.map_dir, cfg.agents, ns.held_out_episodes, ns.held_out_seed,
                                  ns.iterations, **play)
            print(json.dumps({"states": len(train_set.obs), "held_out_states": len(held_out.obs),
                              "playing_net": report(held_out, None)}), flush=True)
            def fed(obs, steps, fields):
                """What the fitted net is fed: the image and the planes asked for."""
                return with_planes(obs, steps() if ns.step_plane else None, cfg.mission_steps,
                                   fields() if ns.field_planes else None)

            planes = None
            if ns.step_plane or ns.field_planes:
                def planes(obs, t, env):
                    return fed(obs, lambda: np.full(len(obs), t), env.fields)

                for data in (train_set, held_out):
                    data.obs = fed(data.obs, lambda: data.steps, lambda: data.fields)
            more = train_set.obs.shape[1] - 3
            start = copy.deepcopy(net) if ns.from_playing else fresh_net(cfg, ns.filters, ns.conv_layers,
                                                                         ns.dilations, more)
            log = []
            fitted = fit(start, train_set, held_out, ns.epochs, ns.lr,
                         log=lambda row: (log.append(row), print(json.dumps(row), flush=True)))
            row = {"parameters": sum(p.numel() for p in fitted.parameters()),
                   "fitted_r_mean": evaluate(fitted, cfg.map_dir, cfg.agents, ns.eval_episodes,
                                             ns.eval_seed, mission_steps=steps, planes=planes)["r_mean"],
                   "playing_r_mean": evaluate(net, cfg.map_dir, cfg.agents, ns.eval_episodes,
                                              ns.eval_seed, mission_steps=steps)["r_mean"],
                   "eval_episodes": ns.eval_episodes, "eval_seed": ns.eval_seed}
            print(json.dumps(row))
            if ns.run_out:
                fitting = {"played_by": str(source), "episodes": ns.episodes, "seed": ns.seed,
                           "epsilon": ns.epsilon, "iterations": ns.iterations, "states": len(train_set.obs),
                           "epochs": ns.epochs, "lr": ns.lr, "agreement": log[-1]}
                save_run(fitted, ns.run_out, cfg, fitting, row["fitted_r_mean"], time.monotonic() - start_s)
                print(f"wrote {ns.run_out}", file=sys.stderr)
        elif ns.command == "curves":
            curves = [Curve.read(run) for run in ns.runs]
            for row in summarise(curves):
                print(json.dumps(row))
            if ns.plot:
                plot(curves, ns.plot)
        elif ns.command == "table":
            print("| policy | N | battery | R_max | R̄ | σ_R | μ_min | μ̄ | collisions/ep | illegal/ep | episodes | train wall (s) |")
            print("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
            for path in ns.models:
                net = OnnxPolicy(path)
                p = net.props
                training = json.loads(p["training"])
                map_dir = net.repo_map_dir()
                batteries = training.get("batteries", False) if ns.batteries is None else ns.batteries
                r = evaluate(net, map_dir, int(p["agents"]), ns.episodes, ns.seed, batteries=batteries,
                             view=p["input_layout"], mission_steps=int(p["max_idleness"]))
                print(f"| {Path(path).stem} | {p['agents']} | {'on' if batteries else 'off'} | {r['r_max']:.2f} "
                      f"| {r['r_mean']:.2f} | {r['r_std']:.2f} | {r['mu_min']:.2f} | {r['mu_mean']:.2f} "
                      f"| {r['collisions_per_episode']:.2f} | {r['illegal_per_episode']:.2f} "
                      f"| {training['episodes']} | {training['wall_time_s']:.0f} |")
    except (ValueError, FileNotFoundError) as err:
        print(f"trainer_export: {err}", file=sys.stderr)
        return 2
    return 0
