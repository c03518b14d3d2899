"""The rail on discrete supports (sleepers) in the moving frame.

Modules
-------
track       ``SleeperTrack``: a generated sleeper-track module with validated numbers
green       the free rail's two waves and the closed-form lattice sums over the supports
rest        receptances at rest by the four residues of the Floquet integral (exact)
moving      a moving harmonic or constant load: Floquet harmonics, deflections (quadrature),
            and the harmonics between two points riding together (any offset)
passage     a train's steady contact forces over the sleepers (a harmonic-balance solve)
decay       EN 15461's decay rate from the exact transfer receptances
quadrature  per-integrand adaptive Gauss–Kronrod quadrature over the real line, and
            Filon panels for integrands that oscillate like exp(i k xi)
"""
