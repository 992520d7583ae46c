"""Drawing a simulation as PySocialForce 1.1.2's ``pysocialforce.plot`` does, for
:class:`groupnav.socialforce.Simulator` (matplotlib is needed, and imported only here).

    from groupnav import socialforce as psf
    sim = psf.Simulator(state, groups=groups, obstacles=obstacles).step(50)
    with psf.plot.SceneVisualizer(sim, "out/crossing") as sv:
        sv.animate()          # out/crossing.gif; or sv.plot() for out/crossing.png

The same calls and file names as the package's: ``plot()`` draws every pedestrian's path
(coloured by group when there are groups) and the obstacles and returns the figure;
``animate()`` builds a ``FuncAnimation`` of the pedestrians as discs and the groups as
outlines; leaving the ``with`` block saves ``output + ".png"`` (or ``".gif"`` after
``animate()``, with ``writer``) when ``output`` is given.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the installation
        raise ImportError(
            "groupnav.socialforce.plot needs matplotlib: pip install matplotlib"
        ) from e
    return plt


class SceneVisualizer:
    """A figure of a finished simulation: paths, or an animation (see the module doc)."""

    def __init__(
        self,
        scene: Any,
        output: str | None = None,
        writer: str = "imagemagick",
        cmap: str = "viridis",
        agent_colors: list[Any] | None = None,
        **kwargs: Any,
    ) -> None:
        plt = _pyplot()
        self.scene = scene
        self.states, self.group_states = scene.get_states()
        self.frames = scene.get_length()
        self.output = output
        self.writer = writer
        self.cmap = cmap
        self.agent_colors = agent_colors
        if agent_colors is not None and len(agent_colors) != self.states.shape[1]:
            raise ValueError(
                f"agent_colors has {len(agent_colors)} colours for {self.states.shape[1]} agents"
            )
        self.fig, self.ax = plt.subplots(**kwargs)
        self.ani: Any = None
        self._discs: list[Any] = []
        self._outlines: list[Any] = []

    def __enter__(self) -> "SceneVisualizer":
        ax = self.ax
        ax.grid(linestyle="dotted")
        ax.set_aspect("equal")
        ax.set_axisbelow(True)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        xy = self.states[:, :, :2].reshape(-1, 2)
        for points in self.scene.get_obstacles():
            if len(points):
                xy = np.vstack([xy, points])
        lo, hi = xy.min(axis=0) - 2.0, xy.max(axis=0) + 2.0
        ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]))
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        plt = _pyplot()
        try:
            if self.output and exc_type is None:
                if self.ani is not None:
                    self.ani.save(self.output + ".gif", writer=self.writer)
                else:
                    self.fig.savefig(self.output + ".png", dpi=300)
        finally:
            plt.close(self.fig)

    def _group_colours(self) -> list[Any]:
        plt = _pyplot()
        groups = self.group_states[0]
        return list(plt.cm.rainbow(np.linspace(0, 1, max(len(groups), 1))))

    def plot_obstacles(self) -> None:
        """Every obstacle's sample points, in black."""
        for points in self.scene.get_obstacles():
            self.ax.plot(points[:, 0], points[:, 1], "-o", color="black", markersize=2.5)

    def plot(self) -> Any:
        """Every pedestrian's path over the frames, coloured by group; returns the figure."""
        self.plot_obstacles()
        groups = self.group_states[0]
        colour_of: dict[int, Any] = {}
        for colour, group in zip(self._group_colours(), groups):
            for ped in group:
                colour_of[int(ped)] = colour
        for ped in range(self.states.shape[1]):
            x, y = self.states[:, ped, 0], self.states[:, ped, 1]
            self.ax.plot(x, y, "-o", label=f"ped {ped}", markersize=2.5, color=colour_of.get(ped))
        self.ax.legend()
        return self.fig

    def animation_init(self) -> tuple[Any, ...]:
        """The first frame: obstacles, a disc per pedestrian, an outline per group."""
        from matplotlib.patches import Circle, Polygon

        self.plot_obstacles()
        norm = max(self.states.shape[1] - 1, 1)
        cmap = _pyplot().get_cmap(self.cmap)
        self._discs = []
        for ped in range(self.states.shape[1]):
            colour = self.agent_colors[ped] if self.agent_colors else cmap(ped / norm)
            disc = Circle(self.states[0, ped, :2], radius=0.2, alpha=0.6, color=colour)
            self.ax.add_patch(disc)
            self._discs.append(disc)
        self._outlines = []
        for group in self.group_states[0]:
            outline = Polygon(
                self.states[0, list(group), :2].reshape(-1, 2), closed=True, fill=False,
                edgecolor="purple", linewidth=2, alpha=0.2,
            )
            self.ax.add_patch(outline)
            self._outlines.append(outline)
        return (*self._discs, *self._outlines)

    def animation_update(self, i: int) -> tuple[Any, ...]:
        """Frame i: the pedestrians' positions and the groups' outlines then."""
        for ped, disc in enumerate(self._discs):
            disc.center = tuple(self.states[i, ped, :2])
        groups = self.group_states[min(i, len(self.group_states) - 1)]
        for outline, group in zip(self._outlines, groups):
            outline.set_xy(self.states[i, list(group), :2].reshape(-1, 2))
        return (*self._discs, *self._outlines)

    def animate(self) -> Any:
        """A ``FuncAnimation`` over every frame (saved as ``output + ".gif"`` on exit)."""
        from matplotlib import animation

        self.ani = animation.FuncAnimation(
            self.fig, self.animation_update, frames=self.frames,
            init_func=self.animation_init, blit=True,
        )
        return self.ani
