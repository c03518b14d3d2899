"""Nonlinear wheel–rail contact in time: Hertz's law with loss of contact.

:func:`~fourtrack.runtime.contact.passage.hertz_passage` runs a passage from the static
state on the track's moving-frame impulse responses (:mod:`.impulse`), the vehicles'
matrices (:mod:`.vehicles`) and Hertz's law solved at each step (:mod:`.hertz`), in the time
loop of :mod:`.stepping`.
"""
