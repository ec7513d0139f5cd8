name: The user starts sorting toys
description: >
  No command: the user throws the red toy into its box; the robot infers
  the rest of the sorting and finishes it.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: red square toy, category: toy, on: table, position: [0.52, 0.35, 0.75]}
    - {name: green cylinder toy, category: toy, on: table, position: [0.45, -0.28, 0.75]}
    - {name: toy box a, category: toy box, on: table, position: [0.66, 0.3, 0.75]}
    - {name: toy box b, category: toy box, on: table, position: [0.64, -0.27, 0.75]}
timeline:
  - {at: 0.5, user: [red square toy grasp red square toy, red square toy throw toy box a]}
expect:
  end:
    - in(red square toy, toy box a)
    - in(green cylinder toy, toy box b)
    - hands empty
    - nothing on the floor
  run:
    paused: true
    order: [green cylinder toy grasp green cylinder toy, green cylinder toy throw toy box b]
    user: [red square toy grasp red square toy, red square toy throw toy box a]
time_limit: 90
