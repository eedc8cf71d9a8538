"""Figures of a test run, in the paper's style (matplotlib, Agg backend; PNG files).

- `plot_trajectories`: the paths of a sample of episodes overlaid on the room (walls, goal discs,
  one colour per agent as in `inducenav.envs.render.AGENT_COLORS`, the white target outlined),
  so the common route shows as a dense bundle and rare routes as faint strands; inducement
  events marked with a green "!" at the inducer and a red "!" at each recipient, crashes with
  an "x". A second panel shows one episode alone (the first in which the target induced).
- `plot_windows`: arrival time of the target and group convergence time, and collisions, per
  window of 50 episodes against the episode index (the paper's Figs. 5d, 6d, 7c, 8c).
- `plot_voice_usage`: the target's voice reminders per episode as a histogram (Fig. 9), with the
  mean per agent beside it.
- `episode_gif`: one episode rendered frame by frame with `render.EpisodeRecorder`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from inducenav.envs.render import AGENT_COLORS, FLOOR, INDUCEE_MARK, INDUCER_MARK, OUTLINE, WALL
from inducenav.evaluation.metrics import COLLISION_WINDOW, agent_matrix, column, n_agents_of
from inducenav.evaluation.rollout import EpisodeLog, Policy, Trajectory
from inducenav.sim import SimConfig, load_scenario


def pyplot():
    """matplotlib's pyplot on the file-only Agg backend (unless one was chosen already), imported on first use."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _rgb(color: Sequence[int]) -> tuple[float, float, float]:
    return tuple(c / 255.0 for c in color)


def agent_rgb(i: int) -> tuple[float, float, float]:
    return _rgb(AGENT_COLORS[i % len(AGENT_COLORS)])


def _is_light(i: int) -> bool:
    r, g, b = AGENT_COLORS[i % len(AGENT_COLORS)]
    return 0.299 * r + 0.587 * g + 0.114 * b > 200


def _outlined(width: float):
    from matplotlib import patheffects

    return [patheffects.Stroke(linewidth=width, foreground=_rgb(OUTLINE)), patheffects.Normal()]


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path


# ----------------------------------------------------------------------------------- trajectories
def _draw_room(ax, scenario, config: SimConfig, goals: np.ndarray) -> None:
    from matplotlib.patches import Circle, Rectangle

    hx, hy = scenario.room[0] / 2.0, scenario.room[1] / 2.0
    ax.add_patch(Rectangle((-hx, -hy), 2 * hx, 2 * hy, facecolor=_rgb(FLOOR), edgecolor="none", zorder=0))
    for x1, y1, x2, y2 in np.asarray(scenario.all_walls):
        ax.plot([x1, x2], [y1, y2], color=_rgb(WALL), linewidth=3.5, solid_capstyle="round", zorder=1)
    r = float(config.goal_radius)
    for i, (gx, gy) in enumerate(np.asarray(goals)):
        col = agent_rgb(i)
        ax.add_patch(Circle((gx, gy), r, facecolor=(*col, 0.25), edgecolor="none", zorder=2))
        ax.add_patch(
            Circle((gx, gy), r, facecolor="none", edgecolor=_rgb(OUTLINE) if _is_light(i) else col, lw=2.2, zorder=2)
        )
        if _is_light(i):
            ax.add_patch(Circle((gx, gy), r - 0.04, facecolor="none", edgecolor=col, lw=1.2, zorder=2))
    ax.set_xlim(-hx - 0.3, hx + 0.3)
    ax.set_ylim(-hy - 0.3, hy + 0.3)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)


def _draw_paths(ax, trajs: Sequence[Trajectory], alpha: float, width: float, mark_size: float) -> None:
    for t in trajs:
        n = t.positions.shape[1]
        for i in range(n):
            alive = t.alive[:, i]
            end = int(np.flatnonzero(alive)[-1]) + 1 if alive.any() else 1
            end = min(end + 1, len(alive))  # include the pose where it crashed
            xy = t.positions[:end, i]
            kw = dict(color=agent_rgb(i), alpha=alpha, linewidth=width, solid_capstyle="round", zorder=3 + (i == 0))
            if _is_light(i):
                kw["path_effects"] = _outlined(width + 1.2)
            ax.plot(xy[:, 0], xy[:, 1], **kw)
            if not alive[-1]:
                ax.plot(
                    *xy[-1], marker="x", color=_rgb(OUTLINE), markersize=6, mew=1.8, alpha=max(alpha, 0.6), zorder=6
                )
        for row, inducer, recipients in t.events:
            _mark(ax, t.positions[row, inducer], INDUCER_MARK, mark_size)
            for j in recipients:
                _mark(ax, t.positions[row, j], INDUCEE_MARK, mark_size)


def _mark(ax, xy: np.ndarray, color: Sequence[int], size: float) -> None:
    ax.text(
        xy[0], xy[1] + 0.03 * size, "!", color=_rgb(color), fontsize=size, fontweight="bold", ha="center",
        va="center", zorder=7, path_effects=_outlined(size / 5.0),
    )  # fmt: skip


def plot_trajectories(
    log: EpisodeLog, scenario: Any, path: str | Path, max_episodes: int = 20, config: SimConfig | None = None
) -> Path:
    """The paths of up to `max_episodes` recorded episodes, overlaid, and one episode alone."""
    plt = pyplot()
    from matplotlib.lines import Line2D

    config = config or SimConfig.default()
    scen = load_scenario(scenario, config)
    trajs = log.trajectories[:max_episodes]
    goals = trajs[0].goals if trajs else scen.goals
    fig, axes = plt.subplots(1, 2, figsize=(11, 6.0), layout="constrained")
    fig.get_layout_engine().set(w_pad=0.08, h_pad=0.1)
    for ax in axes:
        _draw_room(ax, scen, config, goals)
    if trajs:
        alpha = float(np.clip(2.5 / np.sqrt(len(trajs)), 0.2, 0.9))
        _draw_paths(axes[0], trajs, alpha, 1.4, mark_size=9)
        highlight = next((t for t in trajs if any(ev[1] == 0 for ev in t.events)), trajs[0])
        _draw_paths(axes[1], [highlight], 0.95, 2.2, mark_size=14)
        for i in range(highlight.positions.shape[1]):
            x, y = highlight.positions[0, i]
            edge = _rgb(OUTLINE)
            axes[1].plot(x, y, marker="s", color=agent_rgb(i), mec=edge, markersize=8, zorder=5)
        axes[0].set_title(f"{scen.name}: {len(trajs)} episodes overlaid")
        axes[1].set_title(f"{scen.name}: episode {highlight.episode}")
    else:
        axes[0].set_title(f"{scen.name}: no trajectories recorded")
    handles = [
        Line2D([], [], color=agent_rgb(i), lw=2.5, path_effects=_outlined(4) if _is_light(i) else None,
               label=f"agent {i}" + (" (target)" if i == 0 else ""))
        for i in range(scen.n_agents)
    ]  # fmt: skip
    handles += [
        Line2D([], [], ls="", marker="$!$", color=_rgb(INDUCER_MARK), markersize=10, label="inducer"),
        Line2D([], [], ls="", marker="$!$", color=_rgb(INDUCEE_MARK), markersize=10, label="inducee"),
        Line2D([], [], ls="", marker="x", color=_rgb(OUTLINE), label="crash"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 8), frameon=False, fontsize=9)
    return _save(fig, path)


# -------------------------------------------------------------------------------------- windows
def window_stats(records: Sequence[Mapping[str, Any]], window: int = COLLISION_WINDOW) -> dict[str, np.ndarray]:
    """Per consecutive window of `window` episodes (the last may be shorter): end index, target
    arrival time, group convergence time (means), collisions (sum) and collisions per `window`
    episodes (the sum scaled to a whole window, so that a short last window is not read low)."""
    n = len(records)
    starts = np.arange(0, n, window)
    arrival = column(records, "arrival_time_0")
    conv = column(records, "convergence_time")
    crashes = column(records, "crashes_wall") + column(records, "crashes_agent")
    collisions = np.array([crashes[s : s + window].sum() for s in starts])
    size = np.minimum(window, n - starts)
    return {
        "end": starts + size,
        "arrival_time_0": np.array([arrival[s : s + window].mean() for s in starts]),
        "convergence_time": np.array([conv[s : s + window].mean() for s in starts]),
        "collisions": collisions,
        "size": size,
        "collisions_per_window": collisions * window / size,
    }


def plot_windows(records: Sequence[Mapping[str, Any]], path: str | Path, window: int = COLLISION_WINDOW) -> Path:
    """Arrival time and collisions per `window` episodes against the episode index.

    With fewer than four windows' worth of episodes the window shrinks to an eighth of them, so
    a short test still shows a curve.
    """
    plt = pyplot()
    if len(records) < 4 * window:
        window = max(1, len(records) // 8)
    w = window_stats(records, window)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    top.plot(w["end"], w["convergence_time"], "-s", color=agent_rgb(1), ms=5, label="group convergence time")
    top.plot(w["end"], w["arrival_time_0"], "--o", color="0.2", ms=4, label="arrival time, agent 0 (target)")
    top.set_ylabel("time (s)")
    top.grid(alpha=0.3)
    top.legend(fontsize=9)
    bottom.bar(w["end"] - w["size"] / 2.0, w["collisions_per_window"], width=w["size"] * 0.8, color=agent_rgb(2))
    bottom.set_ylabel(f"collisions per {window} episodes")
    bottom.set_ylim(bottom=0)
    bottom.set_xlabel("episodes")
    bottom.grid(alpha=0.3, axis="y")
    top.set_title(f"arrival time and collisions per {window}-episode window ({len(records)} episodes)")
    fig.tight_layout()
    return _save(fig, path)


# ----------------------------------------------------------------------------------- voice usage
def plot_voice_usage(records: Sequence[Mapping[str, Any]], path: str | Path, max_uses: int | None = None) -> Path:
    """The target agent's voice reminders per episode (Fig. 9), and the mean per agent."""
    plt = pyplot()
    N = n_agents_of(records)
    reminders = agent_matrix(records, "voice_reminders", N)
    target = reminders[:, 0].astype(int)
    top = int(max(target.max(initial=0), max_uses or 0))
    counts = np.bincount(target, minlength=top + 1)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [3, 2]})
    x = np.arange(top + 1)
    left.bar(x, counts / len(records) * 100.0, color=agent_rgb(0), edgecolor=_rgb(OUTLINE), linewidth=1.2)
    for xi, c in zip(x, counts, strict=True):
        left.text(xi, c / len(records) * 100.0, str(int(c)), ha="center", va="bottom", fontsize=9)
    left.set_xticks(x)
    left.set_xlabel("voice reminders used by the target agent in an episode")
    left.set_ylabel("episodes (%)")
    left.set_title(f"target agent: {target.mean():.2f} reminders per episode")
    left.grid(alpha=0.3, axis="y")
    mean = reminders.mean(0)
    right.bar(np.arange(N), mean, color=[agent_rgb(i) for i in range(N)], edgecolor=_rgb(OUTLINE), linewidth=1.2)
    right.set_ylim(0, max(float(mean.max()) * 1.15, float(max_uses or 1)))
    right.set_xticks(np.arange(N))
    right.set_xlabel("agent")
    right.set_ylabel("voice reminders per episode")
    right.set_title(f"all agents: {reminders.sum(1).mean():.2f} per episode")
    right.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _save(fig, path)


# ------------------------------------------------------------------------------------------- GIF
def episode_gif(
    policy: Policy,
    scenario: Any,
    env_config: SimConfig,
    path: str | Path,
    seed: int = 0,
    *,
    deterministic: bool = False,
    size: int = 360,
    fps: float | None = None,
) -> tuple[Path, int]:
    """Render one episode of `policy` (1 environment) to a GIF; returns the path and frame count.

    Frames play in real time by default (`fps = 1 / dt`).
    """
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

    from inducenav.envs import InduceNavEnv
    from inducenav.envs.render import EpisodeRecorder

    env = InduceNavEnv(scenario, env_config, num_envs=1, seed=seed)
    recorder = EpisodeRecorder(env.world, 0, size=size)
    exploration = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    with torch.random.fork_rng(devices=[]), torch.no_grad(), set_exploration_type(exploration):
        torch.manual_seed(seed)
        td = env.reset()
        recorder.capture()
        for _ in range(env.world.max_steps):
            td = env.step(policy(td))
            recorder.capture()
            if bool(td.get(("next", "done")).any()):
                break
            td = step_mdp(td, exclude_action=True)
    fps = fps or 1.0 / float(env_config.dt)
    return save_gif(recorder.frames, path, fps=fps), len(recorder)


def save_gif(frames: Sequence[np.ndarray], path: str | Path, fps: float = 10.0, sample: int = 12) -> Path:
    """Frames as a looping GIF with one shared palette (about 6x faster than Pillow's per-frame one).

    The palette is the median cut of a montage of `sample` frames spread over the episode, so
    colours that appear late (markers, crashed agents) are in it.
    """
    from PIL import Image

    if not len(frames):
        raise ValueError("no frames to save")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    picks = np.unique(np.linspace(0, len(frames) - 1, min(sample, len(frames))).round().astype(int))
    montage = Image.fromarray(np.concatenate([np.asarray(frames[i], dtype=np.uint8) for i in picks], axis=0))
    palette = montage.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)).quantize(palette=palette, dither=Image.Dither.NONE)
              for f in frames]  # fmt: skip
    duration = max(10, int(round(1000.0 / fps / 10.0)) * 10)  # GIF stores 1/100 s
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=duration, loop=0)
    return path
