"""Driving (paper: "CARLA Driving Simulator", App. "CARLA-AMT Survey"): highway env, demos, survey, analysis."""
