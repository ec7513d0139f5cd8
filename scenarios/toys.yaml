name: Sorting toys by colour
description: A phrasing the memory did not see in training; red toys go to box a, green to b, blue to c.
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
expect:
  end:
    - in(red triangle toy, toy box a)
    - in(green arc toy, toy box b)
    - in(blue square toy, toy box c)
    - hands empty
    - nothing on the floor
  run:
    order: [red triangle toy throw toy box a, green arc toy throw toy box b, blue square toy throw toy box c]
time_limit: 120
