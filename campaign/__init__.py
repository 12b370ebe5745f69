"""Scripted SITL test campaigns (docs/scenarios.md): scenarios, runner, reports, `acw demo`."""
