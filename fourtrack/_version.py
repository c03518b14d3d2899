"""The version of fourtrack, in one place (``fourtrack.__version__`` reads it)."""

__version__ = "0.1.0"
