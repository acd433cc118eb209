"""Tabular Double Q-learning (`tabular`) and stable-baselines3 helpers (`sb3`); import the one you need."""
