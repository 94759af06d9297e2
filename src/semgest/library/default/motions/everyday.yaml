# Everyday gestures people use while talking.
no_headshake:
  duration: 2.6
  phases: {stroke: [0.5, 1.5], hold: 1.7}
  keys:
    - t: 0.5
      right: {at: [16, 6, 30], elbow: down out, shape: flat, palm: forward, fingers: up}
      head: [0, 18, 0]
    - t: 0.75
      right: {fingers: up out}
      head: [0, -18, 0]
    - t: 1.0
      right: {fingers: up in}
      head: [0, 16, 0]
    - t: 1.25
      right: {fingers: up out}
      head: [0, -14, 0]
    - t: 1.5
      right: {fingers: up}
      head: [0, 4, 0]
yes_nod:
  duration: 2.4
  phases: {stroke: [0.5, 1.3], hold: 1.5}
  keys:
    - t: 0.5
      right: {at: [16, -4, 30], elbow: down out, shape: half_open, palm: down, fingers: forward}
      head: [14, 0, 0]
    - t: 0.75
      right: {at: [16, -10, 31]}
      head: [-4, 0, 0]
    - t: 1.0
      right: {at: [16, -6, 31]}
      head: [14, 0, 0]
    - t: 1.3
      right: {at: [16, -9, 31]}
      head: [0, 0, 0]
come_here:
  duration: 2.6
  phases: {stroke: [0.6, 1.2], hold: 1.7}
  keys:
    - t: 0.6
      right: {at: [14, 0, 38], elbow: down out, shape: flat, palm: up, fingers: forward}
    - t: 0.8
      right: {at: [14, 2, 32], shape: claw}
      head: [4, 0, 0]
    - t: 1.0
      right: {at: [14, 0, 38], shape: flat}
    - t: 1.2
      right: {at: [14, 2, 32], shape: claw}
    - t: 1.5
      right: {at: [14, 0, 36], shape: flat}
calm_down:
  duration: 2.8
  phases: {stroke: [0.6, 1.6], hold: 2.0}
  keys:
    - t: 0.6
      left: &calm {at: [20, 0, 30], elbow: down out, shape: flat, palm: down, fingers: forward}
      right: *calm
    - t: 1.0
      left: &calm2 {at: [21, -10, 31]}
      right: *calm2
      head: [6, 0, 0]
    - t: 1.25
      left: *calm
      right: *calm
      head: [0, 0, 0]
    - t: 1.6
      left: *calm2
      right: *calm2
      head: [6, 0, 0]
    - t: 2.0
      left: *calm2
      right: *calm2
so_so:
  duration: 2.6
  phases: {stroke: [0.55, 1.5], hold: 1.7}
  keys:
    - t: 0.55
      right: {at: [16, 0, 32], elbow: down out, shape: open, palm: down in, fingers: forward}
    - t: 0.8
      right: {palm: down out}
      head: [0, 0, 6]
    - t: 1.05
      right: {palm: down in}
      head: [0, 0, -6]
    - t: 1.3
      right: {palm: down out}
      head: [0, 0, 6]
    - t: 1.5
      right: {palm: down in}
      head: [0, 0, 0]
all_of_you:
  duration: 2.6
  phases: {stroke: [0.55, 1.25], hold: 1.7}
  keys:
    - t: 0.55
      right: {at: [-4, -2, 36], elbow: out down, shape: half_open, palm: up, fingers: forward in}
      head: [0, 10, 0]
    - t: 1.25
      right: {at: [38, -2, 28], fingers: forward out}
      head: [0, -14, 0]
    - t: 1.7
      right: {at: [38, -3, 28]}
me_myself:
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      left: &me {at: [10, 2, 26], elbow: down out, shape: flat, palm: back, fingers: in up}
      right: *me
    - t: 0.95
      left: &me2 {at: [6, 4, 16]}
      right: *me2
      head: [8, 0, 0]
    - t: 1.6
      left: *me2
      right: *me2
go_away:
  duration: 2.2
  phases: {stroke: [0.55, 0.85], hold: 1.3}
  keys:
    - t: 0.55
      right: {at: [10, -4, 24], elbow: down out, shape: flat, palm: back in, fingers: in forward}
    - t: 0.85
      right: {at: [22, -2, 34], palm: forward out, fingers: out forward}
      head: [0, 8, 0]
    - t: 1.3
      right: {at: [23, -3, 34]}
watch_tap:
  duration: 2.8
  phases: {stroke: [0.7, 1.5], hold: 1.9}
  keys:
    - t: 0.55
      left: &wl {at: [0, -6, 28], elbow: down out, shape: relaxed, palm: down, fingers: in forward}
    - t: 0.7
      right: {at: [10, 2, 30], elbow: down out, shape: point, palm: down, fingers: in down}
    - t: 0.9
      right: {at: [8, -3, 28]}
      head: [12, 0, 0]
    - t: 1.1
      right: {at: [10, 2, 30]}
    - t: 1.3
      right: {at: [8, -3, 28]}
    - t: 1.5
      right: {at: [10, 2, 30]}
    - t: 1.9
      left: *wl
      right: {at: [10, 2, 30]}
cup_ear:
  duration: 2.6
  phases: {stroke: [0.6, 1.0], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [20, 22, 14], elbow: down out, shape: cupped, palm: forward, fingers: up}
    - t: 1.0
      right: {at: [16, 30, 4]}
      head: [0, 10, -8]
    - t: 1.8
      right: {at: [16, 30, 4]}
crazy:
  duration: 2.6
  phases: {stroke: [0.6, 1.5], hold: 1.7}
  keys:
    - t: 0.6
      right: {at: [18, 28, 14], elbow: down out, shape: point, palm: forward, fingers: up in}
      head: [0, 0, -6]
    - t: 0.82
      right: {at: [20, 32, 12]}
    - t: 1.05
      right: {at: [18, 30, 9]}
    - t: 1.27
      right: {at: [16, 27, 12]}
    - t: 1.5
      right: {at: [18, 28, 14]}
hurry:
  duration: 2.4
  phases: {stroke: [0.5, 1.3], hold: 1.5}
  keys:
    - t: 0.5
      left: &hr {at: [12, 4, 30], elbow: down out, shape: half_open, palm: in, fingers: forward}
      right: {at: [12, -4, 30], elbow: down out, shape: half_open, palm: in, fingers: forward}
    - t: 0.7
      left: {at: [12, -4, 34]}
      right: {at: [12, 4, 26]}
    - t: 0.9
      left: {at: [12, 4, 30]}
      right: {at: [12, -4, 30]}
    - t: 1.1
      left: {at: [12, -4, 34]}
      right: {at: [12, 4, 26]}
      head: [4, 0, 0]
    - t: 1.3
      left: *hr
      right: {at: [12, -4, 30]}
sleep:
  duration: 2.8
  phases: {stroke: [0.7, 1.1], hold: 2.0}
  keys:
    - t: 0.7
      left: {at: [-6, 22, 18], elbow: down out, shape: flat, palm: in, fingers: up}
      right: {at: [10, 22, 18], elbow: down out, shape: flat, palm: in, fingers: up}
    - t: 1.1
      left: {at: [-8, 26, 12]}
      right: {at: [12, 26, 12]}
      head: [4, 0, -22]
    - t: 2.0
      left: {at: [-8, 26, 12]}
      right: {at: [12, 26, 12]}
      head: [4, 0, -24]
look:
  duration: 2.6
  phases: {stroke: [0.6, 1.2], hold: 1.7}
  keys:
    - t: 0.6
      right: {at: [10, 22, 18], elbow: down out, shape: v, palm: back, fingers: up}
    - t: 0.8
      right: {at: [8, 26, 14]}
    - t: 1.2
      right: {at: [14, 14, 40], shape: point, palm: down in, fingers: forward}
      head: [0, -4, 0]
    - t: 1.7
      right: {at: [14, 14, 40]}
welcome:
  duration: 2.6
  phases: {stroke: [0.6, 1.1], hold: 1.8}
  keys:
    - t: 0.6
      left: &wel {at: [14, -4, 30], elbow: down out, shape: half_open, palm: up in, fingers: forward}
      right: *wel
    - t: 1.1
      left: &wel2 {at: [38, 2, 22], palm: up forward, fingers: out forward}
      right: *wel2
      head: [-4, 0, 0]
      torso: [-3, 0, 0]
    - t: 1.8
      left: *wel2
      right: *wel2
blah_blah:
  duration: 2.6
  phases: {stroke: [0.55, 1.5], hold: 1.7}
  keys:
    - t: 0.55
      right: {at: [18, 10, 26], elbow: down out, shape: flat, palm: in, fingers: forward}
    - t: 0.75
      right: {shape: pinch}
    - t: 0.95
      right: {shape: flat}
      head: [0, 0, 6]
    - t: 1.15
      right: {shape: pinch}
    - t: 1.35
      right: {shape: flat}
    - t: 1.5
      right: {shape: pinch}
hand_raise:
  duration: 2.6
  phases: {stroke: [0.6, 1.0], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [20, 30, 14], elbow: down out, shape: flat, palm: forward, fingers: up}
    - t: 1.0
      right: {at: [20, 58, 8]}
      head: [-4, 0, 0]
    - t: 1.8
      right: {at: [20, 58, 8]}
drink:
  duration: 2.6
  phases: {stroke: [0.6, 1.1], hold: 1.8}
  keys:
    - t: 0.6
      right: {at: [12, 10, 28], elbow: down out, shape: cupped, palm: in, fingers: forward}
    - t: 1.1
      right: {at: [6, 22, 18], fingers: forward up}
      head: [-10, 0, 0]
    - t: 1.8
      right: {at: [6, 22, 18]}
count_on_fingers:
  duration: 2.8
  phases: {stroke: [0.5, 1.7], hold: 1.9}
  keys:
    - t: 0.5
      right: {at: [18, 10, 26], elbow: down out, shape: count1, palm: forward, fingers: up}
    - t: 0.9
      right: {shape: count2}
      head: [3, 0, 0]
    - t: 1.3
      right: {shape: count3}
      head: [0, 0, 0]
    - t: 1.7
      right: {shape: count4}
      head: [3, 0, 0]
