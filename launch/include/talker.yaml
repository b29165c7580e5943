# One test talker; included by demo.yaml and the tests. Arguments it does not get from its
# include take the includer's value of the same name, then the defaults below.
args:
  name: talker
  topic: /demo/moments
  rate_hz: 30
  width: 160
  height: 120
  frame_id: $(env TOFPIPE_FRAME_ID camera0_optical)   # REP-103 optical frame of the data
  crash_after_frames: 0
  restart: on-failure
  max_restarts: 5
nodes:
  - name: $(arg name)
    type: test_talker
    params:
      rate_hz: $(arg rate_hz)
      width: $(arg width)
      height: $(arg height)
      m: 8
      frame_id: $(arg frame_id)
      crash_after_frames: $(arg crash_after_frames)
    remap:
      moments: $(arg topic)
    restart: $(arg restart)
    max_restarts: $(arg max_restarts)
