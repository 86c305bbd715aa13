import numpy as np
import pytest


@pytest.fixture
def poses_csv(tmp_path):
    """30 random poses phi,theta,sigma (deg) in a CSV file."""
    rng = np.random.default_rng(4)
    rows = ["phi,theta,sigma"] + [
        f"{a:.6f},{b:.6f},{c:.6f}"
        for a, b, c in zip(rng.uniform(-180, 180, 30), rng.uniform(0, 140, 30), rng.uniform(-90, 90, 30), strict=True)
    ]
    p = tmp_path / "poses.csv"
    p.write_text("\n".join(rows) + "\n")
    return str(p)
