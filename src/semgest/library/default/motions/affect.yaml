# Affect: feelings shown with the whole upper body.
shrug:
  duration: 2.4
  phases: {stroke: [0.55, 0.9], hold: 1.5}
  keys:
    - t: 0.55
      left: &shrug {at: [22, -14, 20], elbow: down out back, shape: half_open, palm: up, fingers: forward out, lift: 10}
      right: *shrug
    - t: 0.9
      left: &shrug2 {at: [27, -12, 22], lift: 22}
      right: *shrug2
      head: [0, 0, 8]
      torso: [-2, 0, 0]
    - t: 1.5
      left: &shrug3 {at: [27, -13, 22], lift: 18}
      right: *shrug3
      head: [0, 0, 6]
facepalm:
  duration: 2.6
  phases: {stroke: [0.6, 0.95], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [10, 18, 26], elbow: down out, shape: flat, palm: back, fingers: up in}
      head: [6, 0, 0]
    - t: 0.95
      right: {at: [5, 26, 20]}
      head: [18, 0, -4]
      torso: [6, 0, 0]
    - t: 1.8
      right: {at: [5, 26, 20]}
      head: [20, -3, -4]
hand_on_heart:
  duration: 2.6
  phases: {stroke: [0.6, 1.0], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [6, 2, 24], elbow: down out, shape: flat, palm: back, fingers: in up}
    - t: 1.0
      right: {at: [-2, 6, 17]}
      head: [8, 0, 4]
    - t: 1.8
      right: {at: [-2, 6, 17]}
fist_pump:
  duration: 2.2
  phases: {stroke: [0.55, 0.85], hold: 1.3}
  keys:
    - t: 0.55
      right: {at: [20, 20, 18], elbow: down out, shape: fist, palm: in, fingers: forward up}
    - t: 0.85
      right: {at: [20, -2, 22], fingers: forward}
      head: [8, 0, 0]
      torso: [5, 0, 0]
    - t: 1.3
      right: {at: [20, -1, 22]}
applause:
  duration: 2.6
  phases: {stroke: [0.6, 1.5], hold: 1.7}
  keys:
    - t: 0.6
      left: &clapopen {at: [6, 0, 30], elbow: down out, shape: flat, palm: in, fingers: forward up}
      right: *clapopen
    - t: 0.75
      left: &clap {at: [1.8, 0, 30]}
      right: *clap
    - t: 0.9
      left: &open {at: [7, 0, 30]}
      right: *open
    - t: 1.05
      left: *clap
      right: *clap
    - t: 1.2
      left: *open
      right: *open
    - t: 1.35
      left: *clap
      right: *clap
    - t: 1.5
      left: *open
      right: *open
    - t: 1.7
      left: *clap
      right: *clap
head_scratch:
  duration: 2.6
  phases: {stroke: [0.6, 1.5], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [18, 36, 6], elbow: out down, shape: claw, palm: in, fingers: up in}
      head: [4, 0, -8]
    - t: 0.85
      right: {at: [18, 39, 4]}
    - t: 1.1
      right: {at: [18, 36, 6]}
    - t: 1.3
      right: {at: [18, 39, 4]}
    - t: 1.5
      right: {at: [18, 36, 6]}
    - t: 1.8
      right: {at: [18, 37, 5]}
hands_up:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      left: &hup {at: [26, 22, 16], elbow: down out, shape: open, palm: forward, fingers: up}
      right: *hup
    - t: 0.95
      left: &hup2 {at: [28, 36, 14]}
      right: *hup2
      head: [-4, 0, 0]
      torso: [-4, 0, 0]
    - t: 1.6
      left: *hup2
      right: *hup2
cheer:
  duration: 2.4
  phases: {stroke: [0.55, 0.95], hold: 1.6}
  keys:
    - t: 0.55
      left: &cheer {at: [24, 34, 14], elbow: down out, shape: fist, palm: forward in, fingers: up}
      right: *cheer
    - t: 0.95
      left: &cheer2 {at: [24, 50, 8]}
      right: *cheer2
      head: [-10, 0, 0]
    - t: 1.25
      left: &cheer3 {at: [24, 44, 10]}
      right: *cheer3
    - t: 1.6
      left: *cheer2
      right: *cheer2
rub_hands:
  duration: 2.6
  phases: {stroke: [0.6, 1.5], hold: 1.7}
  keys:
    - t: 0.6
      left: &rub {at: [2.5, -6, 28], elbow: down out, shape: flat, palm: in, fingers: forward up}
      right: *rub
    - t: 0.8
      left: {at: [2.5, -6, 32]}
      right: {at: [2.5, -6, 25]}
    - t: 1.0
      left: {at: [2.5, -6, 25]}
      right: {at: [2.5, -6, 32]}
      head: [4, 0, 0]
    - t: 1.2
      left: {at: [2.5, -6, 32]}
      right: {at: [2.5, -6, 25]}
    - t: 1.5
      left: {at: [2.5, -6, 28]}
      right: {at: [2.5, -6, 28]}
pray_please:
  duration: 2.6
  phases: {stroke: [0.6, 1.0], hold: 1.8}
  keys:
    - t: 0.6
      left: &pray {at: [6, 4, 24], elbow: down out, shape: flat, palm: in, fingers: up forward}
      right: *pray
    - t: 1.0
      left: &pray2 {at: [2.2, 8, 24]}
      right: *pray2
      head: [12, 0, 0]
      torso: [6, 0, 0]
    - t: 1.8
      left: *pray2
      right: *pray2
thinking_chin:
  duration: 2.8
  phases: {stroke: [0.6, 1.0], hold: 2.0}
  keys:
    - t: 0.6
      right: {at: [10, 14, 24], elbow: down out, shape: loose_fist, palm: in, fingers: up in}
    - t: 1.0
      right: {at: [5, 22, 18]}
      head: [-4, 6, 6]
    - t: 2.0
      right: {at: [5, 22, 18]}
      head: [-5, 8, 6]
wipe_brow:
  duration: 2.6
  phases: {stroke: [0.7, 1.2], hold: 1.6}
  keys:
    - t: 0.7
      right: {at: [0, 30, 18], elbow: out down, shape: flat, palm: forward, fingers: in}
      head: [4, 0, 0]
    - t: 1.2
      right: {at: [20, 32, 14]}
      head: [-2, 0, 0]
    - t: 1.6
      right: {at: [26, 26, 16]}
cover_mouth:
  duration: 2.4
  phases: {stroke: [0.5, 0.8], hold: 1.6}
  keys:
    - t: 0.5
      right: {at: [8, 16, 28], elbow: down out, shape: flat, palm: back, fingers: up in}
    - t: 0.8
      right: {at: [4, 20, 22]}
      head: [-6, 0, 0]
      torso: [-4, 0, 0]
    - t: 1.6
      right: {at: [4, 20, 22]}
fist_shake:
  duration: 2.4
  phases: {stroke: [0.55, 1.4], hold: 1.6}
  keys:
    - t: 0.55
      right: {at: [16, 10, 30], elbow: down out, shape: fist, palm: in, fingers: forward up}
    - t: 0.75
      right: {at: [16, 4, 32]}
      head: [6, 0, 0]
    - t: 0.95
      right: {at: [16, 10, 30]}
    - t: 1.15
      right: {at: [16, 4, 32]}
    - t: 1.4
      right: {at: [16, 9, 31]}
