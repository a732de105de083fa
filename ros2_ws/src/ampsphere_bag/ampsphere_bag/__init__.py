"""Record, play, inspect, recover and analyse MCAP bags in the rosbag2 layout."""
