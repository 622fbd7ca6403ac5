"""Animated stick figure (pipeline.validate.animation, thesis Figs. 6.7/6.9): a GIF with one frame per
configuration, fixed axes, written atomically."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pipeline.transfer.robot import example_robot_data_dir, load_robot
from pipeline.validate.animation import draw_animation

ROOT = Path(__file__).resolve().parents[2]
ROBOTS_DIR = ROOT / "robots"


@pytest.fixture(scope="module")
def g1():
    import tomllib

    cfg = tomllib.loads((ROBOTS_DIR / "g1.toml").read_text(encoding="utf-8"))
    rel = cfg["robot"]["urdf"].get("file")
    if rel and example_robot_data_dir(rel) is None:
        pytest.skip(f"example-robot-data does not ship {rel}")
    return load_robot("g1", robots_dir=ROBOTS_DIR)


def _walking_root(robot, m: int = 5) -> np.ndarray:
    Q = np.tile(robot.q_nominal, (m, 1))
    Q[:, 0] += np.linspace(0.0, 0.8, m)   # the root moves 0.8 m forward
    return Q


@pytest.mark.parametrize("view", ["oblique", "side"])
def test_gif_has_one_frame_per_configuration(g1, tmp_path, view):
    Q = _walking_root(g1)
    out = tmp_path / "sub" / "walk.gif"
    got = draw_animation(g1, Q, out, times=np.arange(5) * 0.1, fps=5, title="G1", view=view)
    assert got == out and out.is_file()
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames == 5
        assert im.info.get("duration") == 200       # 1000 / fps [ms]
        size = im.size
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=int))
            assert im.size == size                    # fixed canvas
    # the robot moves across a fixed frame: consecutive frames differ
    assert all(np.abs(a - b).sum() > 0 for a, b in zip(frames, frames[1:]))
    assert sorted(p.name for p in out.parent.iterdir()) == ["walk.gif"]   # no temporary file left


def test_without_times_and_overwrite(g1, tmp_path):
    out = tmp_path / "walk.gif"
    out.write_bytes(b"old")
    draw_animation(g1, _walking_root(g1, 3), out)
    with Image.open(out) as im:
        assert im.n_frames == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.gif"]


def test_bad_input_leaves_nothing(g1, tmp_path):
    out = tmp_path / "walk.gif"
    with pytest.raises(ValueError):
        draw_animation(g1, np.zeros((3, 4)), out)
    with pytest.raises(ValueError):
        draw_animation(g1, _walking_root(g1, 3), out, view="top")
    with pytest.raises(ValueError):
        draw_animation(g1, _walking_root(g1, 3), out, times=[0.0, 0.1])
    assert list(tmp_path.iterdir()) == []
