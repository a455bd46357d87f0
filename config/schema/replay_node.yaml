# replay_node's parameters (rosbag2 player with recorded timing).
# The one source of each parameter's name, type, default, range, description and
# read-only flag, in generate_parameter_library's format (validators: tref6_ros.parameters).
# `replay_node --print-params` prints a params file of the defaults.
replay_node:
  bag_path:
    type: string
    default_value: ''
    description: rosbag2 bag (directory or .mcap) to play
  rate:
    type: double
    default_value: 1.0
    description: 'playback speed factor: 1 real time, >1 faster, 0 as fast as possible'
    validation:
      bounds<>: [0.0, 1000.0]
  loop:
    type: bool
    default_value: false
    description: start over at the end of the bag
  start_offset:
    type: double
    default_value: 0.0
    description: skip this many seconds from the start of the bag
    validation:
      bounds<>: [0.0, 1000000.0]
  topics:
    type: string
    default_value: ''
    description: comma-separated topics to play ('' = all topics of the bag)
  publish_clock:
    type: bool
    default_value: false
    description: publish /clock (rosgraph_msgs/Clock) with the bag's time
  clock_rate:
    type: double
    default_value: 100.0
    description: maximum /clock publication rate (Hz)
    validation:
      bounds<>: [1.0, 10000.0]
  start_delay:
    type: double
    default_value: 1.0
    description: seconds to wait after creating publishers (discovery)
    validation:
      bounds<>: [0.0, 60.0]
  wait_for_subscribers:
    type: bool
    default_value: false
    description: after start_delay, also wait until every played topic has a subscriber
  subscriber_timeout:
    type: double
    default_value: 30.0
    description: longest wait for subscribers (s); then play anyway
    validation:
      bounds<>: [0.0, 3600.0]
  match_timeout:
    type: double
    default_value: 5.0
    description: >-
      longest wait (s, after start_delay and wait_for_subscribers) until every publisher has
      matched all the subscriptions the graph reports on its topic; 0 = do not wait
    validation:
      bounds<>: [0.0, 3600.0]
  match_settle:
    type: double
    default_value: 0.5
    description: matched and graph subscription counts must agree, unchanged, this long (s)
    validation:
      bounds<>: [0.0, 60.0]
  restamp:
    type: bool
    default_value: false
    description: >-
      publish messages whose first field is a std_msgs/Header with header.stamp moved by one
      constant offset per pass (the node's clock at the start of the pass minus the bag time the
      pass starts at): equal recorded stamps stay equal, the recorded spacing is kept, and at
      rate 1 the stamps track the clock; zero stamps stay zero
  autostart:
    type: bool
    default_value: true
    description: start playing at start-up (else on ~/play)
  status_period:
    type: double
    default_value: 1.0
    description: seconds between status reports
    validation:
      bounds<>: [0.05, 3600.0]
