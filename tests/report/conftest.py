"""The report tests' shared fixtures: a spy on every figure saved, a check of a PNG."""

import numpy as np
import pytest

from harness.report import arm, arm3d, figures, plotting, pose_figures, time_figures


@pytest.fixture
def drawn(monkeypatch):
    """Records, per saved figure, the texts on its axes and the y scale of each axis."""
    saved = []
    real = plotting.save

    def spy(fig, path):
        saved.append({"path": path, "texts": [t.get_text() for ax in fig.axes for t in ax.texts],
                      "yscales": [ax.get_yscale() for ax in fig.axes]})
        real(fig, path)

    for module in (plotting, figures, time_figures, arm, arm3d, pose_figures):  # each module's own name for save
        monkeypatch.setattr(module, "save", spy)
    return saved


@pytest.fixture
def png_ok():
    """A check that a PNG file opens and is not blank."""
    def check(path):
        from PIL import Image

        img = Image.open(path)
        img.load()
        assert np.asarray(img.convert("L"), dtype=float).std() > 5

    return check
