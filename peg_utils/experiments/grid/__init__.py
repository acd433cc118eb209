"""Grid world (paper: "Comparison with baseline", App. "Discrete-World"): env, scripted demonstrations, experiment."""
