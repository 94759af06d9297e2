# Metaphoric gestures: abstract ideas shown as shapes, sizes and movements.
present_idea:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [12, -8, 26], elbow: down out, shape: half_open, palm: up, fingers: forward out}
    - t: 0.95
      right: {at: [16, -4, 38]}
      head: [3, 0, -3]
    - t: 1.6
      right: {at: [16, -5, 37]}
present_both:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      left: &palmup {at: [12, -8, 26], elbow: down out, shape: half_open, palm: up, fingers: forward out}
      right: *palmup
    - t: 0.95
      left: &palmup2 {at: [18, -5, 36]}
      right: *palmup2
      head: [3, 0, 0]
    - t: 1.6
      left: &palmup3 {at: [18, -6, 35]}
      right: *palmup3
weigh_options:
  duration: 2.6
  phases: {stroke: [0.6, 1.2], hold: 1.8}
  keys:
    - t: 0.6
      left: {at: [22, -6, 28], elbow: down out, shape: cupped, palm: up, fingers: forward out}
      right: {at: [22, -6, 28], elbow: down out, shape: cupped, palm: up, fingers: forward out}
    - t: 0.9
      left: {at: [22, 0, 28]}
      right: {at: [22, -12, 28]}
      head: [0, 6, 4]
    - t: 1.2
      left: {at: [22, -12, 28]}
      right: {at: [22, 0, 28]}
      head: [0, -6, -4]
    - t: 1.5
      left: {at: [22, -3, 28]}
      right: {at: [22, -9, 28]}
      head: [0, 3, 2]
    - t: 1.8
      left: {at: [22, -6, 28]}
      right: {at: [22, -6, 28]}
big:
  duration: 2.4
  phases: {stroke: [0.55, 1.0], hold: 1.6}
  keys:
    - t: 0.55
      left: {at: [14, 2, 30], elbow: down out, shape: claw, palm: in, fingers: forward}
      right: {at: [14, 2, 30], elbow: down out, shape: claw, palm: in, fingers: forward}
    - t: 1.0
      left: {at: [42, 6, 24]}
      right: {at: [42, 6, 24]}
      head: [-3, 0, 0]
      torso: [-2, 0, 0]
    - t: 1.6
      left: {at: [42, 5, 24]}
      right: {at: [42, 5, 24]}
small:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [12, 10, 26], elbow: down out, shape: pinch_open, palm: in forward, fingers: up}
    - t: 0.95
      right: {at: [10, 14, 30], shape: pinch}
      head: [5, 0, -4]
    - t: 1.6
      right: {at: [10, 14, 30]}
growth:
  duration: 2.6
  phases: {stroke: [0.5, 1.3], hold: 1.8}
  keys:
    - t: 0.5
      left: {at: [10, -12, 28], elbow: down out, shape: cupped, palm: in up, fingers: forward}
      right: {at: [10, -12, 28], elbow: down out, shape: cupped, palm: in up, fingers: forward}
    - t: 1.3
      left: {at: [26, 18, 28], shape: open, palm: in, fingers: up forward}
      right: {at: [26, 18, 28], shape: open, palm: in, fingers: up forward}
      head: [-6, 0, 0]
    - t: 1.8
      left: {at: [27, 19, 28]}
      right: {at: [27, 19, 28]}
cut_off:
  duration: 2.2
  phases: {stroke: [0.6, 0.85], hold: 1.4}
  keys:
    - t: 0.6
      right: {at: [-2, 4, 32], elbow: out, shape: flat, palm: down, fingers: forward in}
    - t: 0.85
      right: {at: [32, 0, 32], fingers: forward out}
      head: [0, -8, 0]
    - t: 1.4
      right: {at: [33, 0, 32]}
wipe_away:
  duration: 2.4
  phases: {stroke: [0.6, 1.05], hold: 1.5}
  keys:
    - t: 0.6
      right: {at: [2, -6, 32], elbow: out down, shape: flat, palm: down, fingers: forward in}
    - t: 1.05
      right: {at: [36, -6, 28], fingers: forward out}
      head: [0, -6, 0]
    - t: 1.5
      right: {at: [37, -7, 28]}
together:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      left: {at: [30, 0, 28], elbow: down out, shape: flat, palm: in, fingers: forward}
      right: {at: [30, 0, 28], elbow: down out, shape: flat, palm: in, fingers: forward}
    - t: 1.0
      left: {at: [6, 0, 32]}
      right: {at: [6, 0, 32]}
      head: [4, 0, 0]
    - t: 1.6
      left: {at: [6, 0, 32]}
      right: {at: [6, 0, 32]}
apart:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      left: {at: [6, 0, 32], elbow: down out, shape: flat, palm: in, fingers: forward}
      right: {at: [6, 0, 32], elbow: down out, shape: flat, palm: in, fingers: forward}
    - t: 1.0
      left: {at: [36, 0, 26]}
      right: {at: [36, 0, 26]}
      head: [-2, 0, 0]
    - t: 1.6
      left: {at: [36, 0, 26]}
      right: {at: [36, 0, 26]}
precise:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [14, 6, 28], elbow: down out, shape: pinch_open, palm: in forward, fingers: up forward}
    - t: 0.8
      right: {at: [13, 8, 33], shape: pinch}
      head: [4, 0, 0]
    - t: 1.0
      right: {at: [13, 5, 34]}
    - t: 1.6
      right: {at: [13, 5, 34]}
give:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [10, -4, 20], elbow: down out, shape: cupped, palm: up, fingers: forward}
    - t: 1.0
      right: {at: [12, -2, 44], shape: half_open}
      torso: [3, 0, 0]
      head: [3, 0, 0]
    - t: 1.6
      right: {at: [12, -3, 43]}
grab:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [14, 4, 44], elbow: down out, shape: claw, palm: down forward, fingers: forward}
    - t: 1.0
      right: {at: [14, -2, 26], shape: fist}
      head: [2, 0, 0]
    - t: 1.6
      right: {at: [14, -2, 26]}
push_away:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      left: {at: [16, 4, 20], elbow: down out, shape: flat, palm: forward, fingers: up}
      right: {at: [16, 4, 20], elbow: down out, shape: flat, palm: forward, fingers: up}
    - t: 0.95
      left: {at: [16, 4, 44]}
      right: {at: [16, 4, 44]}
      torso: [-4, 0, 0]
      head: [-4, 0, 0]
    - t: 1.6
      left: {at: [16, 4, 43]}
      right: {at: [16, 4, 43]}
connect:
  duration: 2.4
  phases: {stroke: [0.6, 1.0], hold: 1.6}
  keys:
    - t: 0.6
      left: {at: [28, 2, 30], elbow: down out, shape: point, palm: down, fingers: in forward}
      right: {at: [28, 2, 30], elbow: down out, shape: point, palm: down, fingers: in forward}
    - t: 1.0
      left: {at: [12, 2, 32], fingers: in}
      right: {at: [12, 2, 32], fingers: in}
      head: [4, 0, 0]
    - t: 1.6
      left: {at: [12, 2, 32]}
      right: {at: [12, 2, 32]}
step_by_step:
  duration: 2.6
  phases: {stroke: [0.5, 1.5], hold: 1.8}
  keys:
    - t: 0.5
      right: {at: [2, 4, 30], elbow: out down, shape: flat, palm: in, fingers: forward}
    - t: 0.7
      right: {at: [4, -4, 31]}
    - t: 0.9
      right: {at: [12, 4, 31]}
    - t: 1.1
      right: {at: [14, -4, 31]}
      head: [4, 0, 0]
    - t: 1.3
      right: {at: [22, 4, 30]}
    - t: 1.5
      right: {at: [24, -4, 30]}
      head: [0, 0, 0]
cycle:
  duration: 2.6
  phases: {stroke: [0.5, 1.5], hold: 1.8}
  keys:
    - t: 0.5
      right: {at: [12, 12, 34], elbow: down out, shape: point, palm: down in, fingers: forward up out}
    - t: 0.75
      right: {at: [20, 4, 34]}
    - t: 1.0
      right: {at: [12, -4, 34]}
    - t: 1.25
      right: {at: [4, 4, 34]}
    - t: 1.5
      right: {at: [12, 12, 34]}
everything:
  duration: 2.6
  phases: {stroke: [0.55, 1.15], hold: 1.7}
  keys:
    - t: 0.55
      left: {at: [6, -4, 32], elbow: down out, shape: flat, palm: down, fingers: forward in}
      right: {at: [6, -4, 32], elbow: down out, shape: flat, palm: down, fingers: forward in}
    - t: 1.15
      left: {at: [40, -2, 22], fingers: forward out}
      right: {at: [40, -2, 22], fingers: forward out}
      head: [-3, 0, 0]
    - t: 1.7
      left: {at: [40, -3, 22]}
      right: {at: [40, -3, 22]}
enough:
  duration: 2.4
  phases: {stroke: [0.6, 0.85], hold: 1.5}
  keys:
    - t: 0.6
      left: {at: [-4, -2, 30], elbow: down out, shape: flat, palm: down, fingers: forward in}
      right: {at: [-4, -6, 32], elbow: down out, shape: flat, palm: down, fingers: forward in}
    - t: 0.85
      left: {at: [36, -6, 26], fingers: forward out}
      right: {at: [36, -6, 26], fingers: forward out}
      head: [0, 8, 0]
    - t: 1.5
      left: {at: [36, -7, 26]}
      right: {at: [36, -7, 26]}
      head: [0, 0, 0]
more:
  duration: 2.6
  phases: {stroke: [0.5, 1.4], hold: 1.8}
  keys:
    - t: 0.5
      right: {at: [14, -10, 30], elbow: down out, shape: flat, palm: down, fingers: forward}
    - t: 0.8
      right: {at: [14, -2, 30]}
    - t: 1.1
      right: {at: [14, 6, 30]}
    - t: 1.4
      right: {at: [14, 14, 30]}
      head: [-5, 0, 0]
    - t: 1.8
      right: {at: [14, 14, 30]}
less:
  duration: 2.6
  phases: {stroke: [0.5, 1.4], hold: 1.8}
  keys:
    - t: 0.5
      right: {at: [14, 14, 30], elbow: down out, shape: flat, palm: down, fingers: forward}
    - t: 0.8
      right: {at: [14, 6, 30]}
    - t: 1.1
      right: {at: [14, -2, 30]}
    - t: 1.4
      right: {at: [14, -10, 30]}
      head: [5, 0, 0]
    - t: 1.8
      right: {at: [14, -10, 30]}
