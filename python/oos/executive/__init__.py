"""oos executive: world model, HTN planner, OOS domain, executive node and CLI."""
