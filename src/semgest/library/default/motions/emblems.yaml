# Emblems: conventional signs with a fixed meaning.
thumbs_up:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [14, -6, 26], elbow: down, shape: thumb_up, palm: in, fingers: forward}
    - t: 0.95
      right: {at: [14, 0, 32]}
      head: [4, 0, 0]
    - t: 1.6
      right: {at: [14, 0, 32]}
thumbs_down:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [14, 0, 28], elbow: out, shape: thumb_up, palm: out, fingers: forward}
    - t: 0.95
      right: {at: [14, -6, 32]}
      head: [0, 0, 4]
    - t: 1.6
      right: {at: [14, -6, 32]}
ok_ring:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [16, 6, 26], elbow: down out, shape: ok, palm: forward in, fingers: up}
    - t: 0.95
      right: {at: [15, 10, 32]}
      head: [4, 0, 0]
    - t: 1.6
      right: {at: [15, 9, 31]}
v_sign:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [18, 14, 24], elbow: down out, shape: v, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [18, 20, 28]}
      head: [0, 0, -5]
    - t: 1.6
      right: {at: [18, 19, 28]}
wave_hello:
  duration: 2.6
  phases: {stroke: [0.55, 1.5], hold: 1.8}
  keys:
    - t: 0.55
      right: {at: [24, 26, 18], elbow: down out, shape: open, palm: forward, fingers: up up in}
    - t: 0.8
      right: {fingers: up up out}
      head: [0, 0, -4]
    - t: 1.05
      right: {fingers: up up in}
    - t: 1.3
      right: {fingers: up up out}
    - t: 1.5
      right: {fingers: up up in}
    - t: 1.8
      right: {at: [24, 24, 18], fingers: up}
stop_palm:
  duration: 2.4
  phases: {stroke: [0.6, 0.9], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [14, 8, 24], elbow: down out, shape: flat, palm: forward, fingers: up}
    - t: 0.9
      right: {at: [12, 12, 44]}
      head: [-2, 0, 0]
      torso: [-2, 0, 0]
    - t: 1.6
      right: {at: [12, 12, 43]}
shush:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [8, 18, 22], elbow: down out, shape: point, palm: in, fingers: up}
    - t: 0.95
      right: {at: [3, 24, 16]}
      head: [6, 0, 0]
    - t: 1.6
      right: {at: [3, 24, 16]}
fingers_crossed:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [16, 8, 24], elbow: down out, shape: crossed, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [16, 14, 28]}
      head: [0, 0, -4]
    - t: 1.6
      right: {at: [16, 14, 28]}
call_me:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [16, 18, 18], elbow: down out, shape: call, palm: in, fingers: forward down}
    - t: 0.95
      right: {at: [12, 28, 8]}
      head: [0, 0, -8]
    - t: 1.6
      right: {at: [12, 28, 8]}
finger_wag:
  duration: 2.4
  phases: {stroke: [0.55, 1.45], hold: 1.6}
  keys:
    - t: 0.55
      right: {at: [17, 14, 28], elbow: down out, shape: point, palm: forward, fingers: up up in}
    - t: 0.77
      right: {fingers: up up out}
      head: [0, -6, 0]
    - t: 1.0
      right: {fingers: up up in}
      head: [0, 6, 0]
    - t: 1.22
      right: {fingers: up up out}
      head: [0, -6, 0]
    - t: 1.45
      right: {fingers: up up in}
      head: [0, 0, 0]
beckon_finger:
  duration: 2.4
  phases: {stroke: [0.6, 1.2], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [12, 2, 32], elbow: down out, shape: point, palm: up, fingers: forward}
    - t: 0.8
      right: {shape: hook}
    - t: 1.0
      right: {shape: point}
    - t: 1.2
      right: {shape: hook}
    - t: 1.5
      right: {shape: point}
      head: [-3, 0, 4]
money:
  duration: 2.4
  phases: {stroke: [0.6, 1.45], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [14, 4, 28], elbow: down, shape: pinch, palm: up in, fingers: forward up}
    - t: 0.8
      right: {shape: pinch_open}
    - t: 1.0
      right: {shape: pinch}
    - t: 1.2
      right: {shape: pinch_open}
    - t: 1.45
      right: {shape: pinch}
salute:
  duration: 2.4
  phases: {stroke: [0.6, 0.9], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [20, 22, 18], elbow: out down, shape: flat, palm: down forward, fingers: in up}
    - t: 0.9
      right: {at: [20, 30, 10]}
      head: [-3, 0, 0]
    - t: 1.6
      right: {at: [20, 30, 10]}
