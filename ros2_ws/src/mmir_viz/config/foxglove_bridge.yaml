# Parameters of foxglove_bridge (mmir_viz) at their defaults; README.md documents each.
#   ros2 run mmir_viz foxglove_bridge --ros-args --params-file <this file>
foxglove_bridge:
  ros__parameters:
    # TCP port of the WebSocket server (0 = any free port)
    port: 8765
    # address to listen on; 127.0.0.1 = this machine only, 0.0.0.0 = every interface
    address: 127.0.0.1
    # regular expressions; a topic is bridged if its full name matches one
    topic_whitelist: ['.*']
    # JPEG quality of the <image topic>/jpeg channels, 1..95
    jpeg_quality: 80
    # how often new and vanished topics are looked for [s]
    discovery_period_s: 1.0
    # queue depth of the bridge's subscriptions
    qos_depth: 10
