"""MiR100-like navigation in PyBullet (paper: "Industrial Mobile Robot Navigation"): env, demos, experiment."""
