"""dem2d-analysis render (dem2d_analysis.render): the disks are drawn to
scale where they are, in their colours, and a disk that crosses a periodic
edge shows again on the other side; checked on the pixels of a picture whose
axes fill the canvas, so a point (x, y) of the box is a known pixel."""
import numpy as np
import pytest
from matplotlib import colormaps
from matplotlib.figure import Figure
from PIL import Image

from dem2d_analysis import io, render

CFG = "[domain]\nxmin = 0\nxmax = 10\nymin = 0\nymax = 10\nperiodic_x = true\nperiodic_y = false\n"


def snapshot(**extra):
    p = {"x": np.array([5.0, 9.7]), "y": np.array([5.0, 2.0]), "radius": np.array([1.0, 1.0]),
         "vx": np.array([0.0, 3.0]), "vy": np.array([0.0, 4.0]), "material": np.array([0, 1]),
         "group": np.array([-1, -1]), "motion": np.array([0, 0]), "pe": np.zeros(2), "omega": np.zeros(2),
         "fx": np.zeros(2), "fy": np.zeros(2)}
    p.update(extra)
    return io.Snapshot(path="synthetic", step=7, time=0.5, config=CFG, version="", seed=1, attrs={},
                       particles=p, materials={"name": ["sand", "ice"]}, units={}, groups=[])


def picture(tmp_path, snap, **kw):
    fig = Figure(figsize=(4, 4), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    info = render.draw(ax, snap, **kw)
    ax.set_axis_off()
    if ax.get_legend():
        ax.get_legend().remove()
    fig.savefig(tmp_path / "p.png", dpi=100)
    img = np.asarray(Image.open(tmp_path / "p.png").convert("RGB"), dtype=float) / 255

    def at(x, y):                      # the pixel of box point (x, y): 400 x 400 over 10 x 10
        return img[int(round((10 - y) * 40)), int(round(x * 40))]
    return info, at


def test_disks_are_drawn_where_they_are_in_their_colours_and_across_the_edge(tmp_path):
    info, at = picture(tmp_path, snapshot())
    sand, ice = colormaps["tab10"](0)[:3], colormaps["tab10"](1)[:3]
    assert at(5.0, 5.0) == pytest.approx(sand, abs=0.02)
    assert at(5.0, 5.8) == pytest.approx(sand, abs=0.02)      # inside its radius
    assert at(5.0, 6.3) == pytest.approx((1, 1, 1), abs=0.02)  # outside it
    assert at(9.7, 2.0) == pytest.approx(ice, abs=0.02)
    assert at(0.4, 2.0) == pytest.approx(ice, abs=0.02)       # its image across x = 10
    assert info["images"] == 1 and info["legend"] == ["sand", "ice"]
    _, plain = picture(tmp_path, snapshot(), images=False)
    assert plain(0.4, 2.0) == pytest.approx((1, 1, 1), abs=0.02)


def test_a_number_per_disk_is_drawn_on_its_colour_scale(tmp_path):
    info, at = picture(tmp_path, snapshot(), color="speed", colorbar=False)
    assert info["range"] == [0.0, 5.0]
    cmap = colormaps["viridis"]
    assert at(5.0, 5.0) == pytest.approx(cmap(0.0)[:3], abs=0.02)
    assert at(9.7, 2.0) == pytest.approx(cmap(1.0)[:3], abs=0.02)
    with pytest.raises(ValueError, match="no colouring"):
        render.draw(Figure().subplots(), snapshot(), color="mood")


def test_a_movie_has_a_frame_per_snapshot(run_dem2d, tmp_path):
    from pathlib import Path

    melt = Path(__file__).resolve().parent.parent / "configs" / "melt.ini"
    res = run_dem2d([melt, "-o", "run", "--force", "--quiet", "--set", "run.steps=400",
                     "--set", "output.snapshot_every=100"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    info = render.movie(tmp_path / "run", tmp_path / "m.gif", color="speed", dpi=40)
    assert info["frames"] == 5 and info["steps"] == [0, 100, 200, 300, 400]
    gif = Image.open(tmp_path / "m.gif")
    assert gif.n_frames == 5
    frames = []
    for k in range(gif.n_frames):
        gif.seek(k)
        frames.append(np.asarray(gif.convert("RGB"), dtype=float))
    assert np.abs(frames[0] - frames[-1]).mean() > 1.0      # the disks moved (a melting lattice)
    assert render.movie(tmp_path / "run", tmp_path / "m2.gif", every=2, dpi=40)["steps"] == [0, 200, 400]
    with pytest.raises(ValueError, match="a .gif or an .mp4"):
        render.movie(tmp_path / "run", tmp_path / "m.avi")
