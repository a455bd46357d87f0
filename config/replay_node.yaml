# Defaults of replay_node (ros2 run tref6_ros replay_node --ros-args --params-file config/replay_node.yaml)
replay_node:
  ros__parameters:
    bag_path: ""          # rosbag2 bag directory or .mcap file to play
    rate: 1.0             # 1 real time, >1 faster than real time, 0 as fast as possible
    loop: false
    start_offset: 0.0     # s skipped from the start of the bag
    topics: ""            # comma-separated topics to play; "" = every topic of the bag
    publish_clock: false  # publish /clock with the bag's time (for use_sim_time consumers)
    clock_rate: 100.0     # Hz, upper bound on /clock messages
    start_delay: 1.0      # s between creating publishers and the first message (discovery)
    wait_for_subscribers: false  # also wait until every played topic has a subscriber
    subscriber_timeout: 30.0    # s, longest such wait
    match_timeout: 5.0   # s, longest wait until each publisher matched every subscription the graph reports (0 = no wait)
    match_settle: 0.5    # s the matched and graph counts must agree, unchanged, before playing
    restamp: false       # true: header.stamp + (clock at pass start - bag time at pass start); equal stamps stay equal
    autostart: true       # play at start-up; otherwise call ~/play
    status_period: 1.0    # s between status reports
