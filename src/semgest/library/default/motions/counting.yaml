# Counting one to five: the hand raised beside the shoulder, palm to the listener.
count_one: &count
  duration: 2.4
  phases: {stroke: [0.6, 0.95], hold: 1.6}
  keys:
    - t: 0.6
      right: {at: [18, 10, 26], elbow: down out, shape: count1, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [17, 14, 32]}
      head: [3, 0, 0]
    - t: 1.6
      right: {at: [17, 13, 31]}
count_two:
  <<: *count
  keys:
    - t: 0.6
      right: {at: [18, 10, 26], elbow: down out, shape: count2, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [17, 14, 32]}
      head: [3, 0, 0]
    - t: 1.6
      right: {at: [17, 13, 31]}
count_three:
  <<: *count
  keys:
    - t: 0.6
      right: {at: [18, 10, 26], elbow: down out, shape: count3, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [17, 14, 32]}
      head: [3, 0, 0]
    - t: 1.6
      right: {at: [17, 13, 31]}
count_four:
  <<: *count
  keys:
    - t: 0.6
      right: {at: [18, 10, 26], elbow: down out, shape: count4, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [17, 14, 32]}
      head: [3, 0, 0]
    - t: 1.6
      right: {at: [17, 13, 31]}
count_five:
  <<: *count
  keys:
    - t: 0.6
      right: {at: [18, 10, 26], elbow: down out, shape: count5, palm: forward, fingers: up}
    - t: 0.95
      right: {at: [17, 14, 32]}
      head: [3, 0, 0]
    - t: 1.6
      right: {at: [17, 13, 31]}
