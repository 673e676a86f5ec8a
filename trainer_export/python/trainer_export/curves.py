"""Training speed of finished runs: learning curves against wall time and
against optimisation steps (the seed paper's Fig. 17 form), and the time
each run took to reach 95 % of its final evaluation."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

#: Evaluations averaged for a run's final R̄ (the last ones of the run).
FINAL_EVALS = 3
#: The fraction of the final R̄ a run must reach.
REACH = 0.95


@dataclass
class Curve:
    """One run's periodic evaluations."""

    run: Path
    algorithm: str
    agents: int
    wall_s: list[float]
    updates: list[int]
    r_mean: list[float]

    @classmethod
    def read(cls, run: str | Path) -> "Curve":
        run = Path(run)
        try:
            config = json.loads((run / "config.json").read_text())
            rows = list(csv.DictReader(open(run / "eval.csv")))
        except FileNotFoundError as err:
            raise FileNotFoundError(f"{run}: not a finished run ({Path(err.filename).name} missing)") from None
        if not rows or "network_updates" not in rows[0]:
            raise ValueError(f"{run / 'eval.csv'}: no evaluation with network_updates (a run from before they were "
                             f"recorded, or one stopped before its first evaluation)")
        return cls(run=run, algorithm=str(config["algorithm"]), agents=int(config["agents"]),
                   wall_s=[float(r["wall_s"]) for r in rows], updates=[int(r["network_updates"]) for r in rows],
                   r_mean=[float(r["r_mean"]) for r in rows])

    @property
    def final(self) -> float:
        """The mean of the last ``FINAL_EVALS`` evaluations."""
        tail = self.r_mean[-FINAL_EVALS:]
        return sum(tail) / len(tail)

    def reached(self) -> tuple[float, int]:
        """Wall time (s) and optimisation steps at the first evaluation at
        or above ``REACH`` × the final R̄ (R̄ > 0 here: a patrol earns)."""
        goal = REACH * self.final
        k = next(i for i, r in enumerate(self.r_mean) if r >= goal)
        return self.wall_s[k], self.updates[k]


def summarise(curves: list[Curve]) -> list[dict]:
    """One row per run; with a ddql run of the same fleet, the ratios of
    wall time and optimisation steps to reach 95 % of the final R̄."""
    rows = []
    for c in curves:
        wall, updates = c.reached()
        rows.append({"run": str(c.run), "algorithm": c.algorithm, "agents": c.agents, "final_r": round(c.final, 3),
                     "wall_s_to_95": round(wall, 1), "updates_to_95": updates})
    for row in rows:
        base = next((b for b in rows if b["algorithm"] == "ddql" and b["agents"] == row["agents"]), None)
        if base and row is not base:
            row["wall_ratio_to_ddql"] = round(row["wall_s_to_95"] / base["wall_s_to_95"], 2)
            row["updates_ratio_to_ddql"] = round(row["updates_to_95"] / base["updates_to_95"], 2)
    return rows


def plot(curves: list[Curve], path: str | Path) -> None:
    """Two panels: R̄ against wall time and against optimisation steps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fleets = sorted({c.agents for c in curves})
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for k, c in enumerate(curves):
        label = f"{c.algorithm.upper()} ({c.run.name})"
        axes[0].plot([w / 60 for w in c.wall_s], c.r_mean, "o-", ms=3, color=f"C{k}", label=label)
        axes[1].plot(c.updates, c.r_mean, "o-", ms=3, color=f"C{k}", label=label)
        wall, updates = c.reached()
        axes[0].axvline(wall / 60, color=f"C{k}", ls=":", lw=1)
        axes[1].axvline(updates, color=f"C{k}", ls=":", lw=1)
    axes[0].set_xlabel("wall time (min)")
    axes[1].set_xlabel("optimisation steps (one per boat network updated)")
    axes[0].set_ylabel("R̄ of the periodic evaluation")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[1].legend(loc="lower right", fontsize=8)
    fleet = ", ".join(str(n) for n in fleets)
    fig.suptitle(f"Training speed, N = {fleet}: learning curves (dotted: {REACH:.0%} of each final R̄)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
