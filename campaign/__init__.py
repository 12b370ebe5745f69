"""Scripted SITL test campaigns (issue 7): scenarios, runner, reports, `acw demo`."""
