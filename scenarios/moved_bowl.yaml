name: The bowl is moved mid-task
description: Someone moves the bowl while the robot makes cereal; perception sees it and the pours follow it.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: red bowl, category: bowl, on: table, position: [0.5, 0.05, 0.76]}
    - {name: frosted flakes cereal, category: cereal, on: table, position: [0.58, -0.3, 0.85]}
    - {name: fresh milk, category: milk, on: table, position: [0.55, 0.35, 0.82]}
timeline:
  - {at: 0.5, command: "gimme something to eat with milk"}
  - {at: 12.0, disturbance: {move: red bowl, to: [0.5, 0.18]}}
expect:
  end:
    - contains(red bowl, frosted flakes cereal)
    - contains(red bowl, fresh milk)
    - hands empty
    - nothing on the floor
  run:
    order: [frosted flakes cereal pour red bowl, fresh milk pour red bowl]
time_limit: 120
