"""Image error against a reference, and the time a renderer needs to reach an error.

relMSE is the issue's: mean over pixels and channels of (x − r)² / (r² + 0.01); the 0.01
keeps near-black pixels from dominating. A reference made of two independent halves a, b has
about relMSE(a, b)/4 as its own error (each half has twice the final variance, the difference
of the halves four times), and that error adds to every measurement against it, so the
benchmark reports the measured relMSE minus the reference's own.
"""

import math

import numpy as np


def rel_mse(image, reference):
    return float(np.mean((image - reference) ** 2 / (reference * reference + 0.01)))


def box_average(image, box=4):
    """The image averaged over box × box pixels (the edge rows and columns that do not fill a
    box are dropped): low-frequency error, such as VPL splotches, which per-pixel relMSE hides
    under the pixel noise."""
    h, w = image.shape[0] // box * box, image.shape[1] // box * box
    x = image[:h, :w]
    return x.reshape(h // box, box, w // box, box, -1).mean(axis=(1, 3))


def rel_mse_boxes(image, reference, box=4):
    """relMSE of the box-averaged images (`box_average`)."""
    return rel_mse(box_average(image, box), box_average(reference, box))


def rmse(image, reference):
    return float(np.sqrt(np.mean((image - reference) ** 2)))


def flip(image, reference):
    """Mean HDR-FLIP (the flip-evaluator package); needs linear, non-negative images."""
    import flip_evaluator

    def clean(x):
        return np.ascontiguousarray(np.clip(np.nan_to_num(x), 0.0, None), dtype=np.float32)

    _, mean, _ = flip_evaluator.evaluate(clean(reference), clean(image), "HDR", applyMagma=False)
    return float(mean)


def reference_noise(half_a, half_b):
    """The relMSE of the mean of two independent halves (see the module doc)."""
    mean = 0.5 * (half_a + half_b)
    return float(np.mean((half_a - half_b) ** 2 / (mean * mean + 0.01))) / 4.0


def time_to_reach(points, target):
    """Seconds to reach `target` error, interpolated log–log between the two budgets that
    bracket it; `points` is [(seconds, error)] in increasing budget. None if never reached."""
    previous = None
    for seconds, error in points:
        if error <= target:
            if previous is None:
                return seconds
            (t0, e0), (t1, e1) = previous, (seconds, error)
            if e0 <= 0 or e1 <= 0 or e0 == e1:
                return t1
            f = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
        previous = (seconds, error)
    return None


def extrapolated_time(points, target):
    """For a renderer that did not reach `target` within the run: the time an unbiased
    estimator would need, error ∝ 1/time from its last point. None without points."""
    usable = [(t, e) for t, e in points if e > 0]
    if not usable:
        return None
    t, e = usable[-1]
    return t * e / target
