name: A toy slips into its box
description: >
  The toys, with the green toy slipping from the hand as it is carried over
  its box (a case of bench/disturb.py). It falls into the box, where the
  head camera does not see it: the robot looked for it, found it "not in
  the world" and stopped with the blue toy unsorted. The hand felt it go
  over the box, so the robot knows it is in there: the throw is already
  done, and the blue toy follows.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: blue square toy, category: toy, on: table, position: [0.45, 0.45, 0.75]}
    - {name: red triangle toy, category: toy, on: table, position: [0.45, -0.45, 0.75]}
    - {name: green arc toy, category: toy, on: table, position: [0.45, 0.12, 0.75]}
    - {name: toy box a, category: toy box, on: table, position: [0.62, -0.3, 0.75]}
    - {name: toy box b, category: toy box, on: table, position: [0.62, 0.0, 0.75]}
    - {name: toy box c, category: toy box, on: table, position: [0.62, 0.3, 0.75]}
timeline:
  - {at: 0.5, command: "Could you tidy up the toys into their boxes, please?"}
  - after: {started: green arc toy throw toy box b}
    delay: 1.4502
    disturbance: {drop: green arc toy}
expect:
  end:
    - in(red triangle toy, toy box a)
    - in(green arc toy, toy box b)
    - in(blue square toy, toy box c)
    - hands empty
    - nothing on the floor
  run:
    order: [red triangle toy throw toy box a, blue square toy throw toy box c]
    absent: [green arc toy throw toy box b]
time_limit: 120
