"""Tests of the side-view renderer (wig_gym/envs/rendering.py), independent of the envs."""

from __future__ import annotations

import importlib
import importlib.util
import math
import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pygame")

_PATH = Path(__file__).resolve().parents[1] / "wig_gym" / "envs" / "rendering.py"
if (_PATH.parent / "__init__.py").exists():
    rendering = importlib.import_module("wig_gym.envs.rendering")
else:  # the envs package is not there yet: load the module from its file
    _spec = importlib.util.spec_from_file_location("_wig_rendering", _PATH)
    rendering = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(rendering)

render_frame = rendering.render_frame
C = 1.86
W, H = 600, 400


def view(**kw):
    v = {
        "height_m": 1.0,
        "pitch_deg": 0.0,
        "alpha_deg": 3.0,
        "target_height_m": None,
        "chord_m": C,
        "transition_band_m": (0.5 * C, 2.0 * C),
        "gust_w_mps": 0.0,
        "history_t_s": [],
        "history_h_m": [],
        "throttle": 0.5,
        "elevator_deg": 0.0,
        "t_s": 0.0,
    }
    v.update(kw)
    return v


def mask(frame, rgb):
    return np.all(frame == np.array(rgb, dtype=np.uint8), axis=-1)


def craft_mask(frame):
    m = mask(frame, rendering.CRAFT_RGB)
    assert m.sum() > 1000, "craft not found in the frame"
    return m


def test_frame_shape_dtype_and_fresh_array():
    f = render_frame(view(title="WIGHeightHold-v0"))
    assert f.shape == (H, W, 3) and f.dtype == np.uint8
    assert f.flags.c_contiguous and f.flags.writeable
    g = render_frame(view(), width=320, height=240)
    assert g.shape == (240, 320, 3) and g.dtype == np.uint8
    f[:] = 0  # the caller owns the array: the next frame is unaffected
    assert render_frame(view(title="WIGHeightHold-v0")).any()


def test_craft_moves_up_by_the_height_change():
    lo, hi = render_frame(view(height_m=1.0)), render_frame(view(height_m=3.0))
    rows_lo = np.nonzero(craft_mask(lo))[0].mean()
    rows_hi = np.nonzero(craft_mask(hi))[0].mean()
    expected = rendering.height_to_y(1.0, C) - rendering.height_to_y(3.0, C)  # pixels
    assert expected > 50
    assert rows_lo - rows_hi == pytest.approx(expected, abs=2.0)


def test_craft_position_scales_with_chord():
    # The same h/c gives the same picture whatever the chord in metres.
    a = render_frame(view(height_m=1.5 * C, chord_m=C, transition_band_m=(0.5 * C, 2 * C)))
    b = render_frame(view(height_m=1.5 * 3.0, chord_m=3.0, transition_band_m=(1.5, 6.0)))
    np.testing.assert_array_equal(craft_mask(a), craft_mask(b))


def _nose_row_and_slope(frame):
    rows, cols = np.nonzero(craft_mask(frame))
    nose_row = rows[cols >= cols.max() - 1].mean()
    slope = np.polyfit(cols, rows, 1)[0]  # screen rows per column (rows grow downwards)
    return nose_row, slope


def test_pitch_rotates_the_silhouette():
    nose = {}
    slope = {}
    for p in (-8.0, 0.0, 8.0):
        nose[p], slope[p] = _nose_row_and_slope(render_frame(view(height_m=2.0, pitch_deg=p)))
    # Nose up: the nose rises on screen and the silhouette tilts anticlockwise.
    k = rendering.chord_px()
    rise = 2.0 * k * math.sin(math.radians(8.0))  # nose about 2 chords ahead of the c.g.
    assert nose[0.0] - nose[8.0] > 0.6 * rise
    assert nose[-8.0] - nose[0.0] > 0.6 * rise
    assert slope[8.0] < slope[0.0] < slope[-8.0]


def test_band_is_shaded_in_its_rows():
    lo, hi = 0.5 * C, 2.0 * C
    f = render_frame(view(height_m=0.3, transition_band_m=(lo, hi)))
    x = W - 3  # right edge: clear of the craft, the panel and the band's label

    def warm(frame, h):
        r, _, b = frame[round(rendering.height_to_y(h, C)), x].astype(int)
        return r - b

    assert warm(f, 1.25 * C) > 20  # orange tint over the blue sky
    assert warm(f, 0.6 * C) > 20
    assert warm(f, 1.95 * C) > 20
    assert warm(f, 2.6 * C) < 0  # plain sky above the band
    assert warm(f, 0.25 * C) < 0  # and below it, above the water
    moved = render_frame(view(height_m=0.3, transition_band_m=(3.0 * C, 3.5 * C)))
    assert warm(moved, 1.25 * C) < 0
    assert warm(moved, 3.25 * C) > 20


def test_empty_history_and_no_target():
    f = render_frame(view(target_height_m=None, history_t_s=(), history_h_m=()))
    assert f.shape == (H, W, 3)
    assert not mask(f, rendering.TARGET_RGB).any()
    g = render_frame(view(target_height_m=2.5, history_t_s=np.arange(5.0),
                          history_h_m=[1.0, 1.2, np.nan, 1.3, 1.1]))
    row = mask(g, rendering.TARGET_RGB)[round(rendering.height_to_y(2.5, C))]
    assert row.sum() > W / 3  # the dashed target line across the view
    one = render_frame(view(history_t_s=[0.0], history_h_m=[1.0]))
    assert one.shape == (H, W, 3)


def _gust(frame):
    """(shaft column, shaft mid row, head row, shaft length) of the gust arrow."""
    m = mask(frame, rendering.GUST_RGB)
    col = int(np.argmax(m.sum(axis=0)))
    shaft = np.nonzero(m[:, col])[0]
    head = np.nonzero(m[:, col - 4:col - 1].any(axis=1))[0]  # left half of the head only
    assert shaft.size > 5 and head.size > 0
    return col, shaft.mean(), head.mean(), shaft.size


def test_gust_arrow_points_with_the_gust_and_scales():
    _, mid_up, head_up, len_up = _gust(render_frame(view(height_m=3.0, gust_w_mps=3.0)))
    _, mid_dn, head_dn, len_dn = _gust(render_frame(view(height_m=3.0, gust_w_mps=-3.0)))
    assert head_up < mid_up - 5
    assert head_dn > mid_dn + 5
    _, _, _, len_small = _gust(render_frame(view(height_m=3.0, gust_w_mps=1.0)))
    assert len_up > 2 * len_small
    assert len_dn == pytest.approx(len_up, abs=3)


def test_terminated_banner():
    n_px = W * H
    plain = render_frame(view())
    assert mask(plain, rendering.BANNER_RGB).sum() < 0.001 * n_px
    red = render_frame(view(terminated_reason="hull touched the water"))
    assert mask(red, rendering.BANNER_RGB).sum() > 0.05 * n_px
    long = render_frame(view(terminated_reason="x" * 500))  # cut to fit, no error
    assert mask(long, rendering.BANNER_RGB).sum() > 0.05 * n_px


def test_no_state_leaks_between_frames_and_waves_scroll():
    a = view(height_m=1.2, pitch_deg=2.0, target_height_m=1.0, gust_w_mps=1.0,
             history_t_s=[0.0, 1.0], history_h_m=[1.0, 1.2], t_s=1.0)
    f1 = render_frame(a)
    render_frame(view(height_m=0.2, pitch_deg=-9.0, terminated_reason="x", t_s=7.0), 300, 200)
    np.testing.assert_array_equal(f1, render_frame(a))
    later = render_frame({**a, "t_s": 1.3})
    water = slice(round(rendering.height_to_y(0.0, C)) - 4, H)  # surface and below
    assert (f1[water] != later[water]).any(axis=-1).mean() > 0.02


@pytest.mark.parametrize(
    ("change", "error", "match"),
    [
        ({"height_m": None}, KeyError, "height_m"),
        ({"t_s": None, "chord_m": None}, KeyError, "chord_m"),
        ({"height_m": math.nan}, ValueError, "height_m"),
        ({"pitch_deg": math.inf}, ValueError, "pitch_deg"),
        ({"throttle": "full"}, ValueError, "throttle"),
        ({"target_height_m": math.nan}, ValueError, "target_height_m"),
        ({"chord_m": 0.0}, ValueError, "chord_m"),
        ({"transition_band_m": (3.0, 1.0)}, ValueError, "transition_band_m"),
        ({"transition_band_m": 1.0}, ValueError, "transition_band_m"),
        ({"history_t_s": [0.0, 1.0], "history_h_m": [1.0]}, ValueError, "length"),
    ],
)
def test_bad_view_raises(change, error, match):
    v = view()
    for key, value in change.items():
        if value is None and error is KeyError:
            del v[key]
        else:
            v[key] = value
    with pytest.raises(error, match=match):
        render_frame(v)


def test_bad_size_raises():
    with pytest.raises(ValueError, match="frame size"):
        render_frame(view(), width=10, height=400)
    with pytest.raises(ValueError, match="frame size"):
        render_frame(view(), width=600.0, height=400)


def test_human_window_under_dummy_driver(monkeypatch):
    import pygame

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    win = rendering.HumanWindow(fps=1000)
    assert not win.is_open
    v = view(height_m=2.0, title="WIGHeightHold-v0")
    win.show(v)
    assert win.is_open
    screen = pygame.display.get_surface()
    assert screen.get_size() == (W, H)
    shown = pygame.surfarray.array3d(screen).transpose(1, 0, 2)
    np.testing.assert_array_equal(shown, render_frame(v))
    small = render_frame(v, 300, 200)
    win.show(small)  # a frame of another size resizes the window
    assert pygame.display.get_surface().get_size() == (300, 200)
    with pytest.raises(ValueError, match="uint8"):
        win.show(small.astype(np.float32))
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    win.show(small)  # the user closed the window
    assert win.closed_by_user and not win.is_open
    win.show(small)  # shows again on request
    assert win.is_open
    win.close()
    assert not win.is_open and not pygame.display.get_init()
    win.close()  # idempotent
    assert os.environ["SDL_VIDEODRIVER"] == "dummy"
