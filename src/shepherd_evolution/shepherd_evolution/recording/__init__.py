"""Recording and replay: rosbag2-compatible MCAP bags, graph trials, snapshots (and live views)."""
