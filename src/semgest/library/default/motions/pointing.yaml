# Pointing. Keys: at = wrist [side, up, forward] cm from the upper chest, side towards the
# moving hand's own side. See semgest/library/authoring.py for the format.
point_you:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [12, 4, 32], elbow: down out, shape: point, palm: in down, fingers: forward}
    - t: 0.95
      right: {at: [10, 10, 46]}
      head: [3, 0, 0]
    - t: 1.6
      right: {at: [10, 9, 45]}
point_me:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [20, 2, 30], elbow: out, shape: point, palm: down, fingers: back in in}
    - t: 0.95
      right: {at: [17, 4, 26]}
      head: [6, 0, 0]
      torso: [-3, 0, 0]
    - t: 1.6
      right: {at: [17, 4, 26]}
point_there:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [30, 4, 28], elbow: down out, shape: point, palm: down, fingers: out forward}
      head: [0, -10, 0]
    - t: 0.95
      right: {at: [42, 10, 30]}
      head: [-2, -20, 0]
      torso: [0, -6, 0]
    - t: 1.6
      right: {at: [42, 9, 30]}
point_up:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [16, 24, 16], elbow: out down, shape: point, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [16, 40, 14]}
      head: [-10, -3, 0]
    - t: 1.6
      right: {at: [16, 39, 14]}
point_down:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [12, 2, 30], elbow: out, shape: point, palm: in, fingers: down forward}
    - t: 0.95
      right: {at: [12, -8, 32]}
      head: [8, 0, 0]
    - t: 1.6
      right: {at: [12, -7, 32]}
point_back:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [18, 6, 22], elbow: down out, shape: thumb_up, palm: in back, fingers: up}
    - t: 0.95
      right: {at: [22, 16, 12]}
      head: [0, -12, 0]
    - t: 1.6
      right: {at: [22, 15, 12]}
point_head:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [20, 22, 16], elbow: down out, shape: point, palm: forward, fingers: up in}
    - t: 0.95
      right: {at: [17, 27, 9]}
      head: [4, 5, 6]
    - t: 1.15
      right: {at: [18, 25, 11]}
    - t: 1.35
      right: {at: [17, 27, 9]}
    - t: 1.6
      right: {at: [17, 27, 9]}
point_eye:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [14, 16, 26], elbow: down out, shape: point, palm: in, fingers: up in back}
    - t: 0.95
      right: {at: [12, 24, 22]}
      head: [-3, 0, 0]
    - t: 1.6
      right: {at: [12, 24, 22]}
point_far:
  duration: 2.6
  phases: {stroke: [0.65, 1.05], hold: 1.8}
  keys:
    - t: 0.65
      right: {at: [22, 12, 34], elbow: down out, shape: point, palm: down, fingers: forward out up}
    - t: 1.05
      right: {at: [30, 22, 42]}
      head: [-8, -10, 0]
    - t: 1.8
      right: {at: [30, 21, 41]}
