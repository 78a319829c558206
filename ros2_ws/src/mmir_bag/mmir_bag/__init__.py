"""Recording MMIR runs as rosbag2 (MCAP) bags and reading bags and trajectory CSV files back."""
