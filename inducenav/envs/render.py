"""Top-down RGB frames of a `World` environment, drawn with Pillow, and episode GIF/MP4 recording.

`render_frame(world, env_index)` draws one environment of a batched `World` as a `[size, size, 3]`
`uint8` image: the room floor and every wall segment (outer walls included), each agent's goal disc
as a ring in the agent's colour, the agents as oriented boxes with a heading tick on their front
edge, optional ray sensors and trails, and the paper's markers, a green "!" above an agent that is
inducing right now and a red "!" above an inducee. A line in the top margin gives the scenario and
the episode time.

Colours follow the paper: agent 0 (the target) white with a dark outline, 1 blue, 2 purple, then
orange, green, pink, teal, brown, olive and grey (`AGENT_COLORS`, repeated beyond ten agents).
Agents removed by a crash are drawn faint and crossed out at the pose where they crashed, with a
faint goal ring and no rays or markers.

Drawing happens at `SUPERSAMPLE` times the size and is box-filtered down (anti-aliasing); a 480 x 480
frame costs a few milliseconds. Nothing here runs unless a frame is requested.

`EpisodeRecorder` captures frames (and the positions behind the trails) step by step and writes a
GIF (Pillow) or an MP4 (ffmpeg, from PATH or the `imageio-ffmpeg` package).
"""

from __future__ import annotations

import functools
import importlib.util
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from inducenav.sim import geometry

if TYPE_CHECKING:
    from inducenav.sim import World

# ---------------------------------------------------------------------------------------- style
#: Drawing happens at this multiple of the output size, then is box-filtered down.
SUPERSAMPLE = 2
#: Margin around the room on each side, as a fraction of the image size (holds the caption).
MARGIN_FRACTION = 0.045

BACKGROUND = (38, 41, 47)  # outside the room
FLOOR = (196, 200, 206)
WALL = (52, 56, 64)
OUTLINE = (28, 30, 34)  # agent outlines, the white goal ring's halo, marker outlines
CAPTION = (215, 218, 224)
INDUCER_MARK = (40, 200, 60)  # green "!"
INDUCEE_MARK = (230, 40, 40)  # red "!"

#: Agent colours: the paper's white, blue and purple, then further distinct ones.
AGENT_COLORS: tuple[tuple[int, int, int], ...] = (
    (250, 250, 250),  # 0 white (target)
    (40, 100, 230),  # 1 blue
    (140, 60, 190),  # 2 purple
    (245, 140, 30),  # 3 orange
    (50, 160, 80),  # 4 green
    (230, 90, 160),  # 5 pink
    (0, 165, 180),  # 6 teal
    (140, 95, 55),  # 7 brown
    (175, 175, 40),  # 8 olive
    (120, 120, 120),  # 9 grey
)

#: Ray colours by what the ray hit: wall, agent, inducer (the observation's tag order), nothing.
RAY_COLORS: tuple[tuple[int, int, int], ...] = (
    (235, 165, 20),  # wall: amber
    (0, 150, 225),  # agent: sky blue
    (40, 200, 60),  # inducer: green, like the inducer mark
    (162, 166, 172),  # hit nothing: grey, to the ray's full length
)

# Sizes in metres (converted to pixels with the frame's scale).
WALL_WIDTH = 0.14
GOAL_RING_WIDTH = 0.07
OUTLINE_WIDTH = 0.045
TICK_WIDTH = 0.07
RAY_WIDTH = 0.035
RAY_HIT_RADIUS = 0.06
TRAIL_WIDTH = 0.06
MARK_HEIGHT = 0.85  # height of a "!" glyph
MARK_GAP = 0.1  # between the agent's circumradius and the glyph
REMOVED_ALPHA = 0.35  # a removed agent's colour mixed with the floor


def agent_color(i: int) -> tuple[int, int, int]:
    """The colour of agent `i` (the palette repeats beyond `len(AGENT_COLORS)` agents)."""
    return AGENT_COLORS[i % len(AGENT_COLORS)]


# ------------------------------------------------------------------------------------ transform
def _scale(room: Sequence[float], size: float) -> float:
    """Pixels per metre: the larger room side fills the image less its margins."""
    return size * (1.0 - 2.0 * MARGIN_FRACTION) / max(float(room[0]), float(room[1]))


def world_to_pixel(xy: np.ndarray | Sequence[float], room: Sequence[float], size: int) -> np.ndarray:
    """World points `[..., 2]` (metres, x right, y up, origin at the room's centre) to pixel coordinates.

    Returns float `[..., 2]` as (column, row), with pixel centres at integers: the pixel holding a
    point is `frame[round(row), round(col)]`. The room is centred and scaled so its larger side
    spans the image less `MARGIN_FRACTION` of it on each side.
    """
    xy = np.asarray(xy, dtype=np.float64)
    s = _scale(room, size)
    c = (size - 1) / 2.0
    return np.stack([c + xy[..., 0] * s, c - xy[..., 1] * s], axis=-1)


# ------------------------------------------------------------------------------------- drawing
def _mix(color: Sequence[int], other: Sequence[int], alpha: float) -> tuple[int, int, int]:
    """`alpha` of `color` over `other`."""
    return tuple(int(round(alpha * a + (1.0 - alpha) * b)) for a, b in zip(color, other, strict=True))


def _luminance(color: Sequence[int]) -> float:
    r, g, b = color
    return 0.299 * r + 0.587 * g + 0.114 * b


@functools.lru_cache(maxsize=8)
def _font(px: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=px)
    except (TypeError, OSError, ImportError):  # old Pillow or no FreeType: the fixed bitmap font
        return ImageFont.load_default()


def _pts(a: np.ndarray) -> list[tuple[float, float]]:
    return [(float(x), float(y)) for x, y in np.asarray(a).reshape(-1, 2)]


def _mark(draw, x: float, top: float, height: float, color, outline_px: int) -> None:
    """A "!" glyph `height` pixels tall whose top is at row `top`, centred on column `x`."""
    bar_w = 0.32 * height
    bar_h = 0.64 * height
    dot = 0.26 * height
    # A bar tapering downwards, then a dot.
    draw.polygon(
        [(x - bar_w / 2, top), (x + bar_w / 2, top), (x + bar_w / 3.2, top + bar_h), (x - bar_w / 3.2, top + bar_h)],
        fill=color,
        outline=OUTLINE,
        width=outline_px,
    )
    y0 = top + height - dot
    draw.ellipse([x - dot / 2, y0, x + dot / 2, y0 + dot], fill=color, outline=OUTLINE, width=outline_px)


def _env_rays(world: World, e: int) -> np.ndarray:
    """`world.cast_rays()[e]` `[N, R, 5]`, casting for environment `e` only."""
    return np.asarray(world.cast_rays(envs=slice(e, e + 1))[0], dtype=np.float64)


def render_frame(
    world: World,
    env_index: int = 0,
    *,
    show_rays: bool = False,
    trails: np.ndarray | None = None,
    size: int = 480,
    caption: bool = True,
) -> np.ndarray:
    """Environment `env_index` of `world` as an RGB `uint8` image `[size, size, 3]`.

    `show_rays` draws each live agent's ray sensor to its hit point, coloured by what it hit
    (`RAY_COLORS`). `trails` `[T, N, 2]` are past positions (metres), drawn as one polyline per
    agent in its colour. `caption` writes the scenario name and episode time in the top margin.
    Removed agents are drawn faint and crossed out where they crashed.
    """
    from PIL import Image, ImageDraw

    if size < 16:
        raise ValueError(f"size={size!r} must be >= 16 pixels")
    e = int(env_index)
    if not 0 <= e < world.num_envs:
        raise IndexError(f"env_index={env_index!r} out of range for a world of {world.num_envs} environments")
    k = SUPERSAMPLE
    big = size * k
    room = world.scenario.room
    ppm = _scale(room, big)  # pixels per metre at the drawing resolution

    def px(m: float) -> int:  # a length in metres as a line width in pixels (at least 1)
        return max(1, int(round(m * ppm)))

    def to_px(xy) -> np.ndarray:
        return world_to_pixel(xy, room, big)

    img = Image.new("RGB", (big, big), BACKGROUND)
    draw = ImageDraw.Draw(img)

    # Floor and walls.
    hx, hy = room[0] / 2.0, room[1] / 2.0
    (x0, y0), (x1, y1) = to_px(np.array([[-hx, hy], [hx, -hy]]))
    draw.rectangle([x0, y0, x1, y1], fill=FLOOR)
    wall_w = px(WALL_WIDTH)
    walls = to_px(np.asarray(world.walls, dtype=np.float64).reshape(-1, 2, 2))
    for seg in walls:
        draw.line(_pts(seg), fill=WALL, width=wall_w)
    r_cap = wall_w / 2.0  # round wall ends, so corners and joints look closed
    for x, y in walls.reshape(-1, 2):
        draw.ellipse([x - r_cap, y - r_cap, x + r_cap, y + r_cap], fill=WALL)

    n = world.n_agents
    alive = np.asarray(world.alive[e], dtype=bool)
    pos = np.asarray(world.pos[e], dtype=np.float64)
    heading = np.asarray(world.heading[e], dtype=np.float64)
    colors = [agent_color(i) for i in range(n)]
    faint = [_mix(c, FLOOR, REMOVED_ALPHA) for c in colors]

    # Goals: a ring in the agent's colour over a light tint (the white ring gets a dark halo).
    r_goal = float(world.config.goal_radius) * ppm
    ring_w = px(GOAL_RING_WIDTH)
    goals_px = to_px(world.goal[e])
    for i in range(n):
        gx, gy = goals_px[i]
        col = colors[i] if alive[i] else faint[i]
        box = [gx - r_goal, gy - r_goal, gx + r_goal, gy + r_goal]
        draw.ellipse(box, fill=_mix(col, FLOOR, 0.18 if alive[i] else 0.08))
        if _luminance(colors[i]) > 200 and alive[i]:  # light ring: dark halo for contrast
            draw.ellipse(box, outline=OUTLINE, width=ring_w * 2)
            h = ring_w / 2.0
            draw.ellipse([box[0] + h, box[1] + h, box[2] - h, box[3] - h], outline=col, width=ring_w)
        else:
            draw.ellipse(box, outline=col, width=ring_w)
        c = ring_w * 1.2  # a small cross at the centre
        draw.line([(gx - c, gy), (gx + c, gy)], fill=col if _luminance(col) < 200 else OUTLINE, width=max(1, k))
        draw.line([(gx, gy - c), (gx, gy + c)], fill=col if _luminance(col) < 200 else OUTLINE, width=max(1, k))

    # Trails.
    if trails is not None:
        tr = np.asarray(trails, dtype=np.float64)
        if tr.ndim != 3 or tr.shape[1:] != (n, 2):
            raise ValueError(f"trails must have shape [T, {n}, 2], got {tr.shape}")
        if tr.shape[0] >= 2:
            tr_px = to_px(tr)
            tw = px(TRAIL_WIDTH)
            for i in range(n):
                col = colors[i] if alive[i] else faint[i]
                if _luminance(col) > 200:  # a white trail would vanish on the floor
                    col = _mix(col, OUTLINE, 0.55)
                draw.line(_pts(tr_px[:, i]), fill=col, width=tw, joint="curve")

    # Rays, under the agents (they start at the agent's centre).
    if show_rays:
        rays = _env_rays(world, e)  # [N, R, 5]
        length = float(world.config.sensor.ray_length)
        angles = heading[:, None] + np.asarray(world.ray_offsets)[None, :]  # [N, R]
        frac = rays[..., -1]
        ends = pos[:, None, :] + (frac * length)[..., None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        kind = np.where(rays[..., 3] > 0.5, 3, np.argmax(rays[..., :3], axis=-1))  # [N, R]
        origin_px, ends_px = to_px(pos), to_px(ends)
        rw, rh = px(RAY_WIDTH), RAY_HIT_RADIUS * ppm
        for i in np.flatnonzero(alive):
            ox, oy = origin_px[i]
            for r in range(ends_px.shape[1]):
                ex, ey = ends_px[i, r]
                col = RAY_COLORS[kind[i, r]]
                draw.line([(ox, oy), (ex, ey)], fill=col, width=rw)
                if kind[i, r] != 3:
                    draw.ellipse([ex - rh, ey - rh, ex + rh, ey + rh], fill=col)

    # Agents: oriented boxes with a heading tick on the front edge; removed ones faint and crossed.
    hd, hw = world.config.agent.half_extents
    corners = to_px(geometry.box_corners(pos, heading, (hd, hw)))  # [N, 4, 2]
    forward, _ = geometry.box_axes(heading)
    tick = to_px(np.stack([pos + forward * (0.35 * hd), pos + forward * hd], axis=1))  # [N, 2, 2]
    ow, tw = px(OUTLINE_WIDTH), px(TICK_WIDTH)
    for i in sorted(range(n), key=lambda j: alive[j]):  # live agents on top of removed ones
        quad = _pts(corners[i])
        if alive[i]:
            draw.polygon(quad, fill=colors[i], outline=OUTLINE, width=ow)
            tick_col = OUTLINE if _luminance(colors[i]) > 150 else (245, 245, 245)
            draw.line(_pts(tick[i]), fill=tick_col, width=tw)
        else:
            draw.polygon(quad, fill=faint[i], outline=_mix(OUTLINE, FLOOR, REMOVED_ALPHA + 0.2), width=ow)
            cross = _mix(OUTLINE, FLOOR, 0.7)
            draw.line([quad[0], quad[2]], fill=cross, width=ow)
            draw.line([quad[1], quad[3]], fill=cross, width=ow)

    # Inducement markers above the agents (below them near the room's top wall).
    inducer = np.asarray(world.inducer()[e], dtype=bool) & alive
    inducee = np.asarray(world.inducee()[e], dtype=bool) & alive
    if inducer.any() or inducee.any():
        circ = float(world.config.agent.circumradius)
        h_px = MARK_HEIGHT * ppm
        mow = max(1, px(OUTLINE_WIDTH) // 2 + 1)
        centres = to_px(pos)
        for i in np.flatnonzero(inducer | inducee):
            cx, cy = centres[i]
            top = cy - (circ + MARK_GAP) * ppm - h_px
            if top < y0:  # no room above: below the agent instead
                top = cy + (circ + MARK_GAP) * ppm
            marks = [m for m, on in ((INDUCER_MARK, inducer[i]), (INDUCEE_MARK, inducee[i])) if on]
            step = 0.42 * h_px
            for j, col in enumerate(marks):
                _mark(draw, cx + (j - (len(marks) - 1) / 2.0) * step, top, h_px, col, mow)

    # Caption in the top margin.
    if caption:
        font_px = int(MARGIN_FRACTION * big * 0.62)
        if font_px >= 8:
            t = float(world.t[e]) * float(world.config.dt)
            text = f"{world.scenario.name}   t = {t:4.1f} s"
            draw.text((x0, (y0 - font_px) / 2.0 - k), text, fill=CAPTION, font=_font(font_px))

    if k > 1:
        img = img.reduce(k)
    return np.asarray(img, dtype=np.uint8)


# ------------------------------------------------------------------------------------ recording
def _ffmpeg_exe() -> str | None:
    """An ffmpeg executable: from PATH, else the one the `imageio-ffmpeg` package provides."""
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    if importlib.util.find_spec("imageio_ffmpeg") is not None:
        try:
            import imageio_ffmpeg

            return imageio_ffmpeg.get_ffmpeg_exe()
        except Exception:  # the package is there but found no binary
            return None
    return None


def ffmpeg_available() -> bool:
    """Whether MP4 can be written (ffmpeg on PATH or the `imageio-ffmpeg` package)."""
    return _ffmpeg_exe() is not None


def _check_frames(frames: Sequence[np.ndarray]) -> list[np.ndarray]:
    if len(frames) == 0:
        raise ValueError("no frames to save")
    out = [np.ascontiguousarray(f, dtype=np.uint8) for f in frames]
    shape = out[0].shape
    if len(shape) != 3 or shape[2] != 3:
        raise ValueError(f"frames must be RGB [H, W, 3], got {shape}")
    for f in out:
        if f.shape != shape:
            raise ValueError(f"all frames must have one shape; got {shape} and {f.shape}")
    return out


def save_episode_gif(frames: Sequence[np.ndarray], path: str | Path, fps: float = 10) -> Path:
    """Write RGB frames `[H, W, 3]` as a looping GIF at `fps` frames per second; returns the path.

    GIF stores durations in 1/100 s, so `fps` is honoured to that precision. Pillow merges
    identical consecutive frames into one longer frame (playback time is unchanged);
    `render_frame`'s caption shows the time, so recorded episodes keep one frame per capture.
    """
    from PIL import Image

    frames = _check_frames(frames)
    if fps <= 0:
        raise ValueError(f"fps={fps!r} must be > 0")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f, mode="RGB") for f in frames]
    duration = max(10, int(round(1000.0 / fps / 10.0)) * 10)  # milliseconds, a multiple of 10
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=duration, loop=0)
    return path


def save_episode_mp4(frames: Sequence[np.ndarray], path: str | Path, fps: float = 10) -> Path:
    """Write RGB frames as an H.264 MP4 (MPEG-4 Part 2 where ffmpeg lacks libx264); needs ffmpeg."""
    exe = _ffmpeg_exe()
    if exe is None:
        raise RuntimeError(
            f"cannot write {str(path)!r}: MP4 needs ffmpeg, and none was found (not on PATH and the "
            "imageio-ffmpeg package is not installed); install one (e.g. `pip install imageio-ffmpeg`) "
            "or save a .gif instead"
        )
    frames = _check_frames(frames)
    if fps <= 0:
        raise ValueError(f"fps={fps!r} must be > 0")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames[0].shape[:2]
    data = b"".join(f.tobytes() for f in frames)
    errors = []
    for codec in ("libx264", "mpeg4"):
        cmd = [
            exe, "-y", "-loglevel", "error",
            "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", f"{fps}", "-i", "-",
            "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", codec, "-pix_fmt", "yuv420p", str(path),
        ]  # fmt: skip
        proc = subprocess.run(cmd, input=data, capture_output=True, check=False)
        if proc.returncode == 0:
            return path
        errors.append(f"{codec}: {proc.stderr.decode(errors='replace').strip()[-500:]}")
    raise RuntimeError(f"ffmpeg ({exe}) failed to write {str(path)!r}:\n" + "\n".join(errors))


class EpisodeRecorder:
    """Frames of one environment of a `World`, captured step by step, saved as GIF or MP4.

    Call `capture()` after each `reset` and `step`. With `trail=True` each frame shows the path
    every agent took since its episode began; a new episode (the environment's time going back,
    as after a reset) restarts the trails, while the frames keep accumulating.

        recorder = EpisodeRecorder(world, env_index=0, show_rays=True)
        recorder.capture()
        for _ in range(100):
            world.step(actions)
            recorder.capture()
        recorder.save("episode.gif", fps=10)
    """

    def __init__(
        self,
        world: World,
        env_index: int = 0,
        *,
        show_rays: bool = False,
        trail: bool = True,
        size: int = 480,
        caption: bool = True,
    ) -> None:
        if not 0 <= int(env_index) < world.num_envs:
            raise IndexError(f"env_index={env_index!r} out of range for a world of {world.num_envs} environments")
        self.world = world
        self.env_index = int(env_index)
        self.show_rays = show_rays
        self.trail = trail
        self.size = size
        self.caption = caption
        self.frames: list[np.ndarray] = []
        self._positions: list[np.ndarray] = []
        self._last_t: int | None = None

    def __len__(self) -> int:
        return len(self.frames)

    def clear(self) -> None:
        """Forget the frames and trails captured so far."""
        self.frames.clear()
        self._positions.clear()
        self._last_t = None

    def capture(self) -> np.ndarray:
        """Render the environment as it is now, store the frame and return it."""
        e = self.env_index
        t = int(self.world.t[e])
        if self._last_t is not None and t <= self._last_t:  # a new episode began
            self._positions.clear()
        self._last_t = t
        trails = None
        if self.trail:
            self._positions.append(np.array(self.world.pos[e], dtype=np.float64))
            trails = np.stack(self._positions)
        frame = render_frame(
            self.world, e, show_rays=self.show_rays, trails=trails, size=self.size, caption=self.caption
        )
        self.frames.append(frame)
        return frame

    def save(self, path: str | Path, fps: float = 10) -> Path:
        """Write the frames to `path`: a GIF for `.gif`, an MP4 for `.mp4` (needs ffmpeg)."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".gif":
            return save_episode_gif(self.frames, path, fps=fps)
        if suffix == ".mp4":
            return save_episode_mp4(self.frames, path, fps=fps)
        raise ValueError(f"cannot save {str(path)!r}: the path must end with .gif or .mp4")
