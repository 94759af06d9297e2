# Iconic gestures: the hands draw the shape or path of a thing.
outline_box:
  duration: 3.0
  phases: {stroke: [0.6, 1.6], hold: 2.0}
  keys:
    - t: 0.6
      left: &box {at: [6, 14, 32], elbow: down out, shape: point, palm: down forward, fingers: up forward}
      right: *box
    - t: 0.95
      left: {at: [24, 14, 32]}
      right: {at: [24, 14, 32]}
    - t: 1.3
      left: {at: [24, -10, 32]}
      right: {at: [24, -10, 32]}
      head: [5, 0, 0]
    - t: 1.6
      left: {at: [4, -10, 32]}
      right: {at: [4, -10, 32]}
    - t: 2.0
      left: {at: [4, -10, 32]}
      right: {at: [4, -10, 32]}
ball:
  duration: 2.6
  phases: {stroke: [0.6, 1.3], hold: 1.8}
  keys:
    - t: 0.6
      left: &ball {at: [12, 4, 30], elbow: down out, shape: claw, palm: in, fingers: forward}
      right: *ball
    - t: 0.95
      left: {at: [14, 8, 32], palm: in down}
      right: {at: [14, 0, 32], palm: in up}
    - t: 1.3
      left: {at: [14, 2, 32], palm: in}
      right: {at: [14, 6, 32], palm: in}
      head: [4, 0, 0]
    - t: 1.8
      left: {at: [14, 4, 32]}
      right: {at: [14, 4, 32]}
line:
  duration: 2.6
  phases: {stroke: [0.6, 1.2], hold: 1.7}
  keys:
    - t: 0.6
      right: {at: [-6, 4, 34], elbow: out down, shape: point, palm: down forward, fingers: up forward in}
    - t: 1.2
      right: {at: [34, 4, 32], fingers: up forward}
      head: [0, -10, 0]
    - t: 1.7
      right: {at: [35, 4, 32]}
rising:
  duration: 2.6
  phases: {stroke: [0.5, 1.3], hold: 1.8}
  keys:
    - t: 0.5
      right: {at: [14, -14, 30], elbow: down out, shape: flat, palm: up, fingers: forward}
    - t: 1.3
      right: {at: [18, 24, 30]}
      head: [-8, 0, 0]
    - t: 1.8
      right: {at: [18, 24, 30]}
falling:
  duration: 2.6
  phases: {stroke: [0.6, 1.3], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [18, 24, 30], elbow: down out, shape: flat, palm: down, fingers: forward}
    - t: 1.3
      right: {at: [14, -16, 30]}
      head: [8, 0, 0]
    - t: 1.8
      right: {at: [14, -16, 30]}
tall:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [24, 30, 16], elbow: down out, shape: flat, palm: down, fingers: forward in}
    - t: 1.0
      right: {at: [24, 44, 14]}
      head: [-10, -5, 0]
    - t: 1.6
      right: {at: [24, 44, 14]}
short:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [28, -14, 22], elbow: back out, shape: flat, palm: down, fingers: forward}
    - t: 1.0
      right: {at: [30, -24, 20]}
      head: [8, -8, 0]
    - t: 1.6
      right: {at: [30, -24, 20]}
long:
  duration: 2.6
  phases: {stroke: [0.6, 1.2], hold: 1.7}
  keys:
    - t: 0.6
      left: &long {at: [6, 4, 32], elbow: down out, shape: pinch, palm: forward in, fingers: up}
      right: *long
    - t: 1.2
      left: {at: [40, 4, 26]}
      right: {at: [40, 4, 26]}
    - t: 1.7
      left: {at: [40, 4, 26]}
      right: {at: [40, 4, 26]}
outline_circle:
  duration: 3.0
  phases: {stroke: [0.6, 1.6], hold: 2.0}
  keys:
    - t: 0.6
      left: &circ {at: [6, 18, 32], elbow: down out, shape: point, palm: down forward, fingers: up forward}
      right: *circ
    - t: 0.93
      left: {at: [24, 8, 32]}
      right: {at: [24, 8, 32]}
    - t: 1.26
      left: {at: [22, -8, 32]}
      right: {at: [22, -8, 32]}
    - t: 1.6
      left: {at: [4, -14, 32]}
      right: {at: [4, -14, 32]}
    - t: 2.0
      left: {at: [4, -14, 32]}
      right: {at: [4, -14, 32]}
ups_and_downs:
  duration: 2.8
  phases: {stroke: [0.5, 1.7], hold: 2.0}
  keys:
    - t: 0.5
      right: {at: [0, 0, 32], elbow: out down, shape: flat, palm: down, fingers: forward}
    - t: 0.8
      right: {at: [8, 10, 32]}
    - t: 1.1
      right: {at: [16, -4, 32]}
    - t: 1.4
      right: {at: [24, 10, 31]}
    - t: 1.7
      right: {at: [32, -4, 29]}
    - t: 2.0
      right: {at: [32, -4, 29]}
wall:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      left: &wall {at: [10, 10, 28], elbow: down out, shape: flat, palm: forward, fingers: up}
      right: *wall
    - t: 0.95
      left: {at: [8, 10, 34]}
      right: {at: [8, 10, 34]}
      head: [4, 0, 0]
    - t: 1.6
      left: {at: [8, 10, 34]}
      right: {at: [8, 10, 34]}
far_away:
  duration: 2.6
  phases: {stroke: [0.6, 1.1], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [16, 8, 30], elbow: down out, shape: flat, palm: down in, fingers: forward}
    - t: 1.1
      right: {at: [18, 18, 50], shape: open}
      head: [-6, 0, 0]
      torso: [3, 0, 0]
    - t: 1.8
      right: {at: [18, 18, 49]}
