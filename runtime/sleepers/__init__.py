"""The rail on discrete supports (sleepers) in the moving frame.

Modules
-------
track       ``SleeperTrack``: a generated sleeper-track module with validated numbers
green       the free rail's two waves and the closed-form lattice sums over the supports
rest        receptances at rest by the four residues of the Floquet integral (exact)
moving      moving loads: Floquet harmonics, deflections, harmonics between riding points
residues    a moving harmonic load's Floquet harmonics as sums of residues at the moving poles
pole_count  the argument principle that confirms those poles complete
passage     a train's steady contact forces over the sleepers (a harmonic-balance solve)
impulse     the periodically modulated impulse responses under moving contacts (for time steps)
stationary  a stationary random profile: the bay-averaged PSDs of the cyclostationary response
decay       EN 15461's decay rate from the exact transfer receptances
quadrature  adaptive Gauss–Kronrod over the real line; Filon panels for exp(i k xi)
"""
