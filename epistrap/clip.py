"""A clip of one traced episode: C1 and C4 side by side around the onset, as an animated GIF
(``epistrap analyze --clip``; the report embeds it, #38).

The job's own config is rolled out again with only C1 and C4 and the traced episode's seed
(episode e resets with the same seed under every condition, so the clip is the episode Figure 2
plots, up to the last bits of the float arithmetic), and both envs are rendered off-screen by
MuJoCo (``MUJOCO_GL=egl`` or ``osmesa``; set before mujoco is imported) with a camera that tracks
the torso. Rendering is slow in software (~0.1 s a frame at 200x150), so only a window around
the onset is drawn, every ``stride``-th step.
"""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf, open_dict

from epistrap.utils import EpistrapError

CONDITIONS = ("C1", "C4")


class _Renderers:
    """One MuJoCo renderer per shown row, with a tracking camera (the torso, body 1)."""

    def __init__(self, envs: list, width: int, height: int):
        import mujoco

        self.mujoco = mujoco
        self.items = []
        for env in envs:
            u = env.unwrapped
            renderer = mujoco.Renderer(u.model, height=height, width=width)
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            cam.trackbodyid, cam.distance, cam.elevation, cam.azimuth = 1, 5.5, -8.0, 90.0
            self.items.append((u, renderer, cam))

    def frame(self) -> list[np.ndarray]:
        out = []
        for u, renderer, cam in self.items:
            renderer.update_scene(u.data, camera=cam)
            out.append(renderer.render().copy())
        return out

    def close(self) -> None:
        for _, renderer, _ in self.items:
            renderer.close()


def _labelled(frames: list[np.ndarray], t: int, onset: int, fell: list[bool]):
    """The frames side by side with each condition's name and the step (relative to onset)."""
    from PIL import Image, ImageDraw

    strip = Image.fromarray(np.concatenate(frames, axis=1))
    draw = ImageDraw.Draw(strip)
    w = frames[0].shape[1]
    for i, cond in enumerate(CONDITIONS):
        draw.text((i * w + 4, 3), cond + (" (fell)" if fell[i] else ""), fill=(255, 255, 255))
    draw.text((4, frames[0].shape[0] - 13), f"t = {t} (onset {t - onset:+d})", fill=(255, 255, 0))
    return strip


def render_clip(job_dir: str | Path, episode: int, *, before: int = 30, after: int = 90,
                stride: int = 3, width: int = 180, height: int = 135) -> bytes:  # fmt: skip
    """GIF bytes of ``episode`` of the evaluate job in ``job_dir`` under C1 and C4, from
    ``before`` steps before the onset to ``after`` steps after it."""
    from epistrap.evaluate import prepare_job
    from epistrap.evaluation.driver import Evaluation

    cfg_path = Path(job_dir) / ".hydra" / "config.yaml"
    if not cfg_path.is_file():
        raise EpistrapError(f"clip: {job_dir} is not an evaluate job dir (no .hydra/config.yaml)")
    cfg = OmegaConf.load(cfg_path)
    with open_dict(cfg):
        cfg.conditions, cfg.episodes, cfg.trace_episodes = list(CONDITIONS), int(episode) + 1, 0
        cfg.progress = False
    onset = int(cfg.stressor.onset) if cfg.get("stressor") is not None else 0
    lo, hi = max(0, onset - before), onset + after
    with tempfile.TemporaryDirectory() as tmp:
        job = prepare_job(cfg, Path(tmp))
        run = Evaluation(cfg, job.agent.policy, **job.run_kwargs(), metrics=[])
    rows = [run.batch.jobs.index((c, int(episode))) for c in CONDITIONS]
    images, renderers = [], None

    def after_step(t: int, batch) -> bool:
        nonlocal renderers
        if renderers is None:
            renderers = _Renderers([batch.envs[r] for r in rows], width, height)
        if lo <= t <= hi and (t - lo) % stride == 0:
            fell = [bool(batch.fell[r]) for r in rows]
            images.append(_labelled(renderers.frame(), t, onset, fell))
        return t < hi and bool(batch.alive[rows].any())

    try:
        run.run(False, after_step=after_step)
    finally:
        if renderers is not None:
            renderers.close()
    if not images:
        raise EpistrapError(f"clip: episode {episode} of {job_dir} ended before step {lo}")
    buf = io.BytesIO()
    # one shared 48-colour palette: the checkered floor and two walkers need few colours, and
    # the clip stays a few hundred kB inside the report
    palette = images[len(images) // 2].quantize(colors=48)
    images = [im.quantize(palette=palette, dither=0) for im in images]
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=40 * stride, loop=0, optimize=True)  # fmt: skip
    return buf.getvalue()
