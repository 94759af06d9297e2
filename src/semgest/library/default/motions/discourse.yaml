# Discourse: gestures that structure speech (beats, lists, contrasts).
beat_emphasis:
  duration: 2.2
  phases: {stroke: [0.55, 1.2], hold: 1.4}
  keys:
    - t: 0.55
      right: {at: [16, 0, 30], elbow: down out, shape: half_open, palm: down in, fingers: forward}
    - t: 0.72
      right: {at: [16, -10, 32]}
      head: [6, 0, 0]
    - t: 0.95
      right: {at: [16, -1, 31]}
      head: [0, 0, 0]
    - t: 1.2
      right: {at: [16, -10, 32]}
      head: [6, 0, 0]
    - t: 1.4
      right: {at: [16, -9, 32]}
beat_both:
  duration: 2.2
  phases: {stroke: [0.55, 1.2], hold: 1.4}
  keys:
    - t: 0.55
      left: &bb {at: [16, 2, 30], elbow: down out, shape: half_open, palm: in, fingers: forward}
      right: *bb
    - t: 0.72
      left: &bb2 {at: [16, -8, 32]}
      right: *bb2
      head: [6, 0, 0]
    - t: 0.95
      left: &bb3 {at: [16, 1, 31]}
      right: *bb3
      head: [0, 0, 0]
    - t: 1.2
      left: *bb2
      right: *bb2
      head: [6, 0, 0]
    - t: 1.4
      left: *bb2
      right: *bb2
list_first:
  duration: 2.6
  phases: {stroke: [0.7, 1.05], hold: 1.7}
  keys:
    - t: 0.55
      left: &lh {at: [14, 4, 30], elbow: down out, shape: count3, palm: back in, fingers: up in}
    - t: 0.7
      right: {at: [14, 19, 34.5], elbow: down out, shape: point, palm: down, fingers: in up}
    - t: 0.9
      right: {at: [10, 21, 38.5]}
      head: [6, 4, 0]
    - t: 1.05
      right: {at: [11, 21, 37.5]}
    - t: 1.7
      left: *lh
      right: {at: [11, 21, 37.5]}
list_second:
  duration: 2.6
  phases: {stroke: [0.7, 1.05], hold: 1.7}
  keys:
    - t: 0.55
      left: *lh
    - t: 0.7
      right: {at: [16.5, 18.5, 35.5], elbow: down out, shape: point, palm: down, fingers: in up}
    - t: 0.9
      right: {at: [12.5, 20.5, 39.5]}
      head: [6, 4, 0]
    - t: 1.05
      right: {at: [13.5, 20.5, 38.5]}
    - t: 1.7
      left: *lh
      right: {at: [13.5, 20.5, 38.5]}
list_third:
  duration: 2.6
  phases: {stroke: [0.7, 1.05], hold: 1.7}
  keys:
    - t: 0.55
      left: *lh
    - t: 0.7
      right: {at: [17.5, 15, 37], elbow: down out, shape: point, palm: down, fingers: in up}
    - t: 0.9
      right: {at: [13.5, 17, 41]}
      head: [6, 4, 0]
    - t: 1.05
      right: {at: [14.5, 17, 40]}
    - t: 1.7
      left: *lh
      right: {at: [14.5, 17, 40]}
ring_beat:
  duration: 2.2
  phases: {stroke: [0.55, 1.2], hold: 1.4}
  keys:
    - t: 0.55
      right: {at: [14, 6, 28], elbow: down out, shape: ok, palm: in, fingers: forward up}
    - t: 0.72
      right: {at: [14, -2, 33]}
      head: [5, 0, 0]
    - t: 0.95
      right: {at: [14, 5, 30]}
      head: [0, 0, 0]
    - t: 1.2
      right: {at: [14, -2, 33]}
      head: [5, 0, 0]
    - t: 1.4
      right: {at: [14, -1, 33]}
and_so_on:
  duration: 2.6
  phases: {stroke: [0.5, 1.5], hold: 1.7}
  keys:
    - t: 0.5
      right: {at: [16, 4, 28], elbow: down out, shape: half_open, palm: in up, fingers: forward}
    - t: 0.75
      right: {at: [18, -4, 34]}
    - t: 1.0
      right: {at: [20, 4, 36]}
    - t: 1.25
      right: {at: [22, -4, 38]}
    - t: 1.5
      right: {at: [24, 4, 38]}
      head: [0, -6, 0]
however:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [14, -4, 32], elbow: down out, shape: half_open, palm: down, fingers: forward}
    - t: 1.0
      right: {at: [20, -2, 32], palm: up}
      head: [0, 0, 6]
    - t: 1.6
      right: {at: [20, -3, 32]}
explain:
  duration: 2.6
  phases: {stroke: [0.6, 1.1], hold: 1.8}
  keys:
    - t: 0.6
      left: &ex {at: [12, -4, 30], elbow: down out, shape: half_open, palm: in up, fingers: forward}
      right: *ex
    - t: 1.1
      left: &ex2 {at: [22, 0, 34]}
      right: *ex2
      head: [3, 0, 0]
    - t: 1.8
      left: &ex3 {at: [22, -1, 34]}
      right: *ex3
exactly:
  duration: 2.2
  phases: {stroke: [0.55, 1.1], hold: 1.4}
  keys:
    - t: 0.55
      right: {at: [14, 4, 32], elbow: down out, shape: point, palm: in down, fingers: forward}
    - t: 0.75
      right: {at: [13, 0, 40]}
      head: [6, 0, 0]
    - t: 0.92
      right: {at: [13, 4, 35]}
      head: [0, 0, 0]
    - t: 1.1
      right: {at: [13, 0, 40]}
      head: [6, 0, 0]
    - t: 1.4
      right: {at: [13, 1, 39]}
one_moment:
  duration: 2.6
  phases: {stroke: [0.6, 0.95], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [16, 12, 26], elbow: down out, shape: point, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [16, 18, 30]}
      head: [0, 0, -4]
    - t: 1.8
      right: {at: [16, 18, 30]}
idea:
  duration: 2.4
  phases: {stroke: [0.5, 0.8], hold: 1.6}
  keys:
    - t: 0.5
      right: {at: [16, 20, 18], elbow: down out, shape: point, palm: forward in, fingers: up}
    - t: 0.8
      right: {at: [16, 32, 16]}
      head: [-10, 0, 0]
      torso: [-3, 0, 0]
    - t: 1.6
      right: {at: [16, 31, 16]}
what_question:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [18, -8, 28], elbow: down out, shape: half_open, palm: up, fingers: forward out}
    - t: 0.8
      right: {at: [20, -4, 32]}
      head: [-4, 0, 8]
    - t: 1.0
      right: {at: [20, -8, 32]}
    - t: 1.6
      right: {at: [20, -7, 32]}
      head: [-4, 0, 8]
