"""Rendering of the gust-alleviation environment: the spanwise deflection and twist (Agg).

One frame per call of ``GustAlleviationEnv.render()`` (``render_mode="rgb_array"``): the
deflection w(y) and twist phi(y) along the span from the modal coordinates of the current
state, the failure limit and the actuator band. The env's ``metadata["render_fps"]`` is 1 / dt:
a video with one frame per step (``gymnasium.wrappers.RecordVideo``) plays in real time.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from wing_env.config import WingConfig
from wing_env.pipeline import build_beam
from wing_env.structure.beam import field_matrices

__all__ = ["WingFigure", "span_fields"]


class WingFigure:
    """Matplotlib (Agg) figure of the spanwise deflection and twist, redrawn per frame."""

    def __init__(
        self,
        fields: tuple[np.ndarray, np.ndarray, np.ndarray],
        *,
        semispan: float,
        band: tuple[float, float],
        limit: float,
        twist_scale: float,
    ) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        eta, self._w, self._phi = fields
        y = eta * semispan
        self._fig = Figure(figsize=(6.4, 4.0), dpi=80)
        self._canvas = FigureCanvasAgg(self._fig)
        ax_w, ax_p = self._fig.subplots(2, 1, sharex=True)
        for ax in (ax_w, ax_p):
            ax.axvspan(band[0] * semispan, band[1] * semispan, color="0.9", lw=0)
            ax.axhline(0.0, color="0.6", lw=0.8)
            ax.grid(True, lw=0.3)
        ax_w.axhline(limit, color="tab:red", ls="--", lw=0.8)
        ax_w.axhline(-limit, color="tab:red", ls="--", lw=0.8)
        ax_w.set_ylim(-1.2 * limit, 1.2 * limit)
        ax_w.set_ylabel("deflection w [m]")
        deg = math.degrees(twist_scale)
        ax_p.set_ylim(-deg, deg)
        ax_p.set_ylabel("twist phi [deg]")
        ax_p.set_xlabel("span y [m] (grey: actuator band)")
        ax_p.set_xlim(0.0, semispan)
        (self._line_w,) = ax_w.plot(y, np.zeros_like(y), color="tab:blue", lw=2)
        (self._line_p,) = ax_p.plot(y, np.zeros_like(y), color="tab:green", lw=2)
        self._title = self._fig.suptitle("", fontsize=9, family="monospace")
        self._fig.tight_layout()

    def draw(self, xi: np.ndarray, title: str) -> np.ndarray:
        """RGB frame (H, W, 3) uint8 of the modal coordinates ``xi`` with a title line."""
        self._line_w.set_ydata(self._w @ xi)
        self._line_p.set_ydata(np.degrees(self._phi @ xi))
        self._title.set_text(title)
        self._canvas.draw()
        return np.asarray(self._canvas.buffer_rgba())[..., :3].copy()


@functools.lru_cache(maxsize=16)
def span_fields(cfg: WingConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(eta, w per modal coordinate [m], phi per modal coordinate [rad]) on 41 stations."""
    eta = np.linspace(0.0, 1.0, 41)
    f = field_matrices(build_beam(cfg), eta)
    return eta, f.w, f.phi
