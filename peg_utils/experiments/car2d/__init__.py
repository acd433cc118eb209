"""2D kinematic car (App. "2D Driving Simulator"): env, scripted demonstrations, learned rewards and PPO."""
