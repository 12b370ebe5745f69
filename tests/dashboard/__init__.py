"""Tests of the operator dashboard."""
