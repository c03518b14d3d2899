"""Forces linear between time steps: the hat's spectrum and its images.

A force history known at the steps ``t_n = n dt`` and linear between them is ``sum_n N[n]
hat((t - t_n) / dt)``; the hat's transform is ``dt sinc^2(Omega dt / 2)``.  A track's
discrete impulse response for such forces is the inverse FFT of its receptance times that
spectrum, folded into the band ``|Omega| < pi / dt``: the band itself and ``IMAGES`` images
on each side (the receptance and the hat both fall beyond the band).  Used by the impulse
responses of the continuous track (:mod:`~fourtrack.runtime.contact.impulse`), of the rail on
sleepers under moving contacts (:mod:`~fourtrack.runtime.sleepers.impulse`) and at fixed
points (:mod:`~fourtrack.runtime.contact.sleeper_points`).
"""

from __future__ import annotations

import numpy as np

#: Spectral images folded in on each side of the band.
IMAGES = 2


def hat_weights(idx: np.ndarray, n_p: int, p: int) -> np.ndarray:
    """The hat's spectrum ``sinc^2(Omega dt / 2)`` at the frequency indices ``idx`` (of a
    period of ``n_p`` steps) of image ``p``; the outermost images tapered so that the folded
    spectrum stays continuous at the band's edges (cut abruptly, its jump there leaves a
    ``1/k`` tail in the response; the two tapers add up to one image)."""
    lam = np.sinc(np.asarray(idx) / n_p) ** 2       # numpy's sinc is sin(pi x) / (pi x)
    if abs(p) == IMAGES:
        lam = lam * 0.5 * (1 + np.cos(np.pi * (np.abs(idx) / n_p - IMAGES + 0.5)))
    return lam
