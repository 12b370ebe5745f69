"""The GCS test doubles live in gcs/testing.py (the benchmark uses them too)."""

from gcs.testing import GcsProcess, ScriptedCompanion, cli  # noqa: F401
