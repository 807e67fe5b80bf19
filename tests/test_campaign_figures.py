"""Campaign figures: which ones are drawn, and that they are real PNGs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from harness.campaign.figures import polar_pairs, write_figures


def test_polar_pairs_found() -> None:
    cols = ["wind.steady.speed_mps", "wind.steady.from_deg", "estimation.e.magnitude", "estimation.e.toward_deg",
            "guidance.l1.period_s"]
    assert polar_pairs(cols) == [("wind.steady", "wind.steady.speed_mps", "wind.steady.from_deg"),
                                 ("estimation.e", "estimation.e.magnitude", "estimation.e.toward_deg")]
    assert polar_pairs(["wind.steady.speed_mps"]) == []


def test_write_figures(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    rows = []
    for scn in ("s1", "s2"):
        for v in (0, 4, 8):
            for d in (0, 90, 180, 270):
                for c in ("nmpc", "l1"):
                    rows.append({"scenario": scn, "controller": c, "status": "completed", "no_data": "",
                                 "wind.steady.speed_mps": v, "wind.steady.from_deg": d,
                                 "random.draw": 0, "initial.heading_deg": rng.uniform(0, 360),
                                 "xtrack_rms_settled_m": rng.uniform(0, v + 1),
                                 "xtrack_max_settled_m": rng.uniform(0, 3 * v + 1)})
    df = pd.DataFrame(rows)
    df["wind.steady.speed_mps"] = df["wind.steady.speed_mps"].astype("Int64")
    paths = write_figures(df, ["wind.steady.speed_mps", "wind.steady.from_deg", "random.draw", "initial.heading_deg"],
                          ["nmpc", "l1"], tmp_path / "figures")
    names = sorted(p.name for p in paths)
    assert names == sorted([f"{m}_vs_{k}.png" for m in ("xtrack_rms_settled_m", "xtrack_max_settled_m")
                            for k in ("wind.steady.speed_mps", "wind.steady.from_deg", "initial.heading_deg")]
                           + [f"polar_{m}_wind.steady.png" for m in ("xtrack_rms_settled_m", "xtrack_max_settled_m")]
                           + [f"box_{m}.png" for m in ("xtrack_rms_settled_m", "xtrack_max_settled_m")])
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
