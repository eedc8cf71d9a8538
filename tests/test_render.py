"""Rendering: frame layout, the paper's colours and markers, rays, removed agents, GIF/MP4 recording."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from inducenav.envs import render
from inducenav.envs.render import (
    AGENT_COLORS,
    INDUCEE_MARK,
    INDUCER_MARK,
    EpisodeRecorder,
    render_frame,
    save_episode_gif,
    world_to_pixel,
)
from inducenav.sim import SimConfig, World

SIZE = 240  # small frames keep the tests fast; the default is 480

PAIR = {
    "name": "t",
    "n_agents": 2,
    "room": [15.0, 15.0],
    "walls": [],
    "agents": [{"spawn": [0.0, 0.0, 0.0], "goal": [5.0, 0.0]}, {"spawn": [1.5, 0.0, 0.0], "goal": [-5.0, 0.0]}],
}


def pixel(frame: np.ndarray, world: World, xy) -> np.ndarray:
    col, row = np.round(world_to_pixel(xy, world.scenario.room, frame.shape[0])).astype(int)
    return frame[row, col].astype(int)


def near(rgb: np.ndarray, color, tol: int = 12) -> bool:
    return bool(np.abs(rgb - np.array(color)).max() <= tol)


def color_mask(frame: np.ndarray, color, tol: int = 40) -> np.ndarray:
    return np.abs(frame.astype(int) - np.array(color)).max(-1) <= tol


def test_frame_shape_dtype_and_content():
    world = World("s3")
    frame = render_frame(world, size=SIZE)
    assert frame.shape == (SIZE, SIZE, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 30
    assert render_frame(world).shape == (480, 480, 3)  # the default size


def test_world_to_pixel():
    room, size = (15.0, 15.0), 480
    centre = world_to_pixel([0.0, 0.0], room, size)
    np.testing.assert_allclose(centre, [(size - 1) / 2] * 2)
    (x0, y0), (x1, y1) = world_to_pixel(np.array([[-7.5, 7.5], [7.5, -7.5]]), room, size)
    assert 0 < x0 < x1 < size - 1 and 0 < y0 < y1 < size - 1  # y up: the top-left corner has the lower row
    np.testing.assert_allclose(x0 + x1, size - 1)
    assert world_to_pixel(np.zeros((4, 3, 2)), room, size).shape == (4, 3, 2)


def test_agents_have_the_papers_colours():
    world = World("s3")
    frame = render_frame(world, size=SIZE)
    for i, name in enumerate(["white", "blue", "purple"]):
        rgb = pixel(frame, world, world.pos[0, i])
        assert near(rgb, AGENT_COLORS[i]), (name, rgb)
    assert near(np.array(AGENT_COLORS[0]), (255, 255, 255), tol=10)
    assert AGENT_COLORS[1][2] > 200 and AGENT_COLORS[1][0] < 80  # blue
    assert AGENT_COLORS[2][0] > 100 and AGENT_COLORS[2][2] > 150 and AGENT_COLORS[2][1] < 100  # purple
    assert len(set(AGENT_COLORS)) == len(AGENT_COLORS)


def test_other_env_index_and_bounds():
    world = World("s1", SimConfig.default(spawn="random"), num_envs=3, seed=0)
    frames = [render_frame(world, e, size=SIZE) for e in range(3)]
    assert not np.array_equal(frames[0], frames[1])
    rgb = pixel(frames[2], world, world.pos[2, 1])
    assert near(rgb, AGENT_COLORS[1])
    with pytest.raises(IndexError):
        render_frame(world, 3)


def _marks(frame: np.ndarray):
    return color_mask(frame, INDUCER_MARK), color_mask(frame, INDUCEE_MARK)


def test_inducer_green_and_inducee_red_marks():
    world = World(PAIR)
    green, red = _marks(render_frame(world, size=SIZE))
    assert not green.any() and not red.any()
    actions = np.zeros((1, 2, 3), dtype=np.int64)
    actions[..., 2] = [1, 0]  # agent 0 presses the voice reminder next to agent 1
    world.step(actions)
    assert world.inducer()[0].tolist() == [True, False] and world.inducee()[0].tolist() == [False, True]
    frame = render_frame(world, size=SIZE)
    green, red = _marks(frame)
    assert green.sum() > 10 and red.sum() > 10
    rows_g, cols_g = np.nonzero(green)
    rows_r, cols_r = np.nonzero(red)
    (c0, r0), (c1, r1) = world_to_pixel(world.pos[0], world.scenario.room, SIZE)
    assert rows_g.max() < r0 and rows_r.max() < r1  # above the agents
    assert np.abs(cols_g - c0).max() < np.abs(cols_g - c1).min()  # green over agent 0
    assert np.abs(cols_r - c1).max() < np.abs(cols_r - c0).min()  # red over agent 1


def test_rays_change_the_image():
    world = World("s3")
    off = render_frame(world, size=SIZE)
    on = render_frame(world, show_rays=True, size=SIZE)
    assert (np.abs(on.astype(int) - off.astype(int)).max(-1) > 10).sum() > 500


def test_rays_of_one_env_match_the_full_cast():
    world = World("s2_1", SimConfig.default(spawn="random"), num_envs=4, seed=1)
    full = world.cast_rays()
    for e in range(4):
        np.testing.assert_array_equal(render._env_rays(world, e), full[e])


def test_removed_agent_is_not_drawn_as_before():
    world = World(PAIR)
    before = render_frame(world, size=SIZE)
    assert near(pixel(before, world, world.pos[0, 1]), AGENT_COLORS[1])
    world.alive[0, 1] = False  # as after a crash
    after = render_frame(world, size=SIZE, show_rays=True)
    assert not near(pixel(after, world, world.pos[0, 1]), AGENT_COLORS[1], tol=40)
    assert near(pixel(after, world, world.pos[0, 0]), AGENT_COLORS[0])


def test_trails_are_drawn():
    world = World(PAIR)
    trail = np.stack([world.pos[0] + [0.0, dy] for dy in np.linspace(-3.0, 0.0, 8)])  # [T, N, 2]
    plain = render_frame(world, size=SIZE)
    with_trail = render_frame(world, trails=trail, size=SIZE)
    assert (np.abs(with_trail.astype(int) - plain.astype(int)).max(-1) > 30).sum() > 50
    with pytest.raises(ValueError):
        render_frame(world, trails=np.zeros((3, 5, 2)))


def test_recorder_gif_has_one_frame_per_capture(tmp_path):
    world = World(PAIR)
    rec = EpisodeRecorder(world, env_index=0, show_rays=True, trail=True, size=SIZE)
    rec.capture()
    actions = np.zeros((1, 2, 3), dtype=np.int64)
    actions[0, 0, 1] = 2  # agent 0 turns; agent 1 stands still
    for _ in range(10):
        world.step(actions)
        rec.capture()
    path = rec.save(tmp_path / "episode.gif", fps=10)
    assert path.exists() and len(rec) == 11
    with Image.open(path) as gif:
        assert gif.n_frames == 11
        assert gif.size == (SIZE, SIZE)
        assert gif.info["duration"] == 100
    with pytest.raises(ValueError):
        rec.save(tmp_path / "episode.png")


def test_recorder_restarts_trails_on_reset():
    world = World(PAIR)
    rec = EpisodeRecorder(world, size=SIZE)
    rec.capture()
    world.step(np.zeros((1, 2, 3), dtype=np.int64))
    rec.capture()
    assert len(rec._positions) == 2
    world.reset()
    rec.capture()
    assert len(rec._positions) == 1 and len(rec) == 3


def test_save_episode_gif(tmp_path):
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 256, (32, 48, 3), dtype=np.uint8) for _ in range(4)]
    path = save_episode_gif(frames, tmp_path / "sub" / "f.gif", fps=5)
    with Image.open(path) as gif:
        assert gif.n_frames == 4 and gif.size == (48, 32)
    with pytest.raises(ValueError):
        save_episode_gif([], tmp_path / "empty.gif")


def test_mp4_without_ffmpeg_raises(tmp_path, monkeypatch):
    monkeypatch.setattr(render, "_ffmpeg_exe", lambda: None)
    rec = EpisodeRecorder(World(PAIR), size=SIZE)
    rec.capture()
    with pytest.raises(RuntimeError, match="ffmpeg"):
        rec.save(tmp_path / "episode.mp4")


@pytest.mark.skipif(not render.ffmpeg_available(), reason="ffmpeg is not available")
def test_mp4(tmp_path):
    world = World(PAIR)
    rec = EpisodeRecorder(world, size=SIZE)
    rec.capture()
    for _ in range(5):
        world.step(np.zeros((1, 2, 3), dtype=np.int64))
        rec.capture()
    path = rec.save(tmp_path / "episode.mp4", fps=10)
    assert path.exists() and path.stat().st_size > 1000
