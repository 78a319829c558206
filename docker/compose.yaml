# The MMIR sim stack in a container:  docker compose -f docker/compose.yaml up
# Host networking with LOCALHOST discovery: ros2 topic list / rviz2 / Foxglove on the host see it.
# Not exercised by CI (no Docker engine there).
services:
  sim:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: mmir:jazzy
    command: ["ros2", "launch", "mmir_bringup", "mmir.launch.py", "backend:=sim"]
    network_mode: host
    ipc: host          # Fast DDS shared-memory transport with processes on the host
    environment:
      ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-0}"
      ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
    volumes:
      - ../runs:/ws/runs   # bags recorded in the container land in ./runs
    stop_signal: SIGINT
