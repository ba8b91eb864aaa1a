"""What a render produced: one RenderOutcome per view, RenderOutcomes for a render's views and
view layers, and the recorder through which callers of ``bpy.ops.render.render`` get them.

In background mode Blender's "Render Result" has no readable pixels and the operator returns
no Python values, so the CLI and the tests render inside ``record_outcomes()``: while it is
active, each call of the RenderEngine's render() hands it the outcomes render_final returned.
Outside it nothing is kept.
"""

import contextlib
from dataclasses import dataclass, field

import numpy as np


@dataclass
class RenderOutcome:
    """The result of one render: the image and what happened on the way."""

    image: np.ndarray  # float32 (H, W, 3), linear scene-referred RGB, top row first
    # float32 (H, W) coverage with Film > Transparent, else None (every pixel opaque)
    alpha: np.ndarray = None
    passes: int = 0
    elapsed: float = 0.0
    stats: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    error: str = ""
    cancelled: bool = False
    view_layer: str = ""
    view: str = ""  # the multiview eye ("left", "right"), "" without multiview
    # With technique passes: {dial_core technique name: float32 (H, W, 3)}, like ``image``.
    techniques: dict = field(default_factory=dict)


def rgba_to_rgb(rgba):
    """The outcome's image from the core's RGBA: RGB, non-finite values as 0."""
    image = np.asarray(rgba, dtype=np.float32)[..., :3]
    return np.ascontiguousarray(np.nan_to_num(image, nan=0.0, posinf=0.0, neginf=0.0))


def rgba_alpha(rgba):
    """The outcome's alpha from the core's RGBA, in [0, 1] (NaN as opaque)."""
    alpha = np.asarray(rgba, dtype=np.float32)[..., 3]
    return np.ascontiguousarray(np.clip(np.nan_to_num(alpha, nan=1.0), 0.0, 1.0))


class RenderOutcomes(dict):
    """Outcomes keyed by (view layer name, view name), view "" without multiview, in the order
    rendered. ``last`` is the first view's outcome of the view layer rendered last (the one a
    single-layer render reports), None before any."""

    def __init__(self):
        super().__init__()
        self.last = None

    @classmethod
    def of_view_layer(cls, outcomes):
        """The outcomes of one view layer's views (first view first), as render_final makes them."""
        made = cls()
        for outcome in outcomes:
            made[(outcome.view_layer, outcome.view)] = outcome
        made.last = outcomes[0]
        return made

    def extend(self, other):
        """Take in the outcomes of another render (a later view layer)."""
        self.update(other)
        if other.last is not None:
            self.last = other.last

    def by_view_layer(self):
        """{view layer name: its first view's outcome}."""
        layers = {}
        for (layer, _view), outcome in self.items():
            layers.setdefault(layer, outcome)
        return layers

    def failed(self):
        """The outcomes, of every view of every layer, that report an error."""
        return [outcome for outcome in self.values() if outcome.error]


_recorders = []  # the RenderOutcomes of the record_outcomes() blocks being run, innermost last


@contextlib.contextmanager
def record_outcomes():
    """``with record_outcomes() as outcomes: bpy.ops.render.render(...)``: ``outcomes``
    (RenderOutcomes) receives every final render made inside the block."""
    outcomes = RenderOutcomes()
    _recorders.append(outcomes)
    try:
        yield outcomes
    finally:
        _recorders.remove(outcomes)


def record(outcomes):
    """Hand the outcomes of a final render to every active recorder (none: they are dropped)."""
    for recorder in _recorders:
        recorder.extend(outcomes)
    return outcomes
