# The demo graph: a synthetic MomentFrame talker and a listener that checks and reports them,
# over the real shared-memory transport.
#   tofpipe launch launch/demo.yaml                       # 160x120, m = 8, 30 Hz
#   tofpipe launch launch/demo.yaml rate_hz:=60 width:=640 height:=480
#   tofpipe topic hz /demo/moments      tofpipe node list  (in another terminal)
args:
  rate_hz: {default: 30, description: "talker frame rate [Hz]"}
  width: {default: 160, description: "frame width [px] (<= 640)"}
  height: {default: 120, description: "frame height [px] (<= 480)"}
  topic: {default: /demo/moments, description: "the topic between talker and listener"}
include:
  - file: include/talker.yaml
    args: {name: talker, topic: $(arg topic)}
nodes:
  - name: listener
    type: test_listener
    params:
      queue_capacity: 4
    remap:
      moments: $(arg topic)
    restart: on-failure
