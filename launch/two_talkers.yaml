# Include and substitution example: the same talker file twice, as two cameras on their own
# topics, and one listener per camera. Check it without running:
#   tofpipe launch launch/two_talkers.yaml --check --print rate_hz:=15
args:
  rate_hz: 30   # both talkers inherit it (talker.yaml declares rate_hz too)
include:
  - file: include/talker.yaml
    args: {name: cam0_talker, topic: /cam0/moments}
  - file: include/talker.yaml
    args: {name: cam1_talker, topic: /cam1/moments, width: 320, height: 240,
           frame_id: camera1_optical}
nodes:
  - name: cam0_listener
    type: test_listener
    remap: {moments: /cam0/moments}
  - name: cam1_listener
    type: test_listener
    remap: {moments: /cam1/moments}
