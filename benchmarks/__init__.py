"""fourtrack's benchmarks: an asv suite (``bench_*.py``) and the side-by-side harness
``run.py``.  ``bash scripts/bench`` runs the suite in the project's ``.venv`` and prints the
ratio of every fourtrack row to its baseline; ``asv continuous HEAD~1 HEAD`` or ``asv compare
A B`` show what changed between two commits (see the docs' "Benchmarks" page)."""
