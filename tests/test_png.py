"""The PNG encoder (``harness/png.py``): a standard file any reader opens, pixels exact."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from harness.png import SIGNATURE, encode_png, write_png


def test_rgb_and_rgba_read_back_exactly(tmp_path) -> None:
    rng = np.random.default_rng(1)
    rgba = rng.integers(0, 256, size=(37, 53, 4), dtype=np.uint8)
    for pixels in (rgba, np.ascontiguousarray(rgba[:, :, :3])):
        path = write_png(pixels, tmp_path / "x.png", dpi=110)
        assert path.read_bytes()[:8] == SIGNATURE
        with Image.open(path) as im:
            im.load()
            assert im.mode == "RGB" and im.size == (53, 37)
            assert im.info["dpi"] == pytest.approx((110, 110), abs=0.01)
            assert im.info["Software"] == "fw-nmpc-harness"
            np.testing.assert_array_equal(np.asarray(im), rgba[:, :, :3])  # alpha dropped


def test_bad_arrays_are_refused() -> None:
    with pytest.raises(ValueError, match="uint8"):
        encode_png(np.zeros((4, 4, 3), dtype=float))
    with pytest.raises(ValueError, match=r"\(H, W, 3\|4\)"):
        encode_png(np.zeros((4, 4), dtype=np.uint8))


def test_flat_figures_compress_well() -> None:
    white = np.full((880, 1430, 3), 255, dtype=np.uint8)
    white[400:402, :, :] = 0
    assert len(encode_png(white)) < 20_000  # 3.8 MB of pixels
