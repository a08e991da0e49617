"""Distributing trials: ROS sim_worker nodes (remote.py) and cluster backends."""
