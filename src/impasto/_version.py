"""impasto's version, written once: the package, its metadata (pyproject.toml) and every file it writes read it here."""

__version__ = "0.1.0"
