"""Tests of the operator dashboard (issue 8)."""
