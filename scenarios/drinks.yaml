name: A glass of orange juice
description: The drink the command names is poured into the first container and set back.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: coke, category: drink, on: table, position: [0.6, 0.35, 0.8]}
    - {name: orange juice, category: drink, on: table, position: [0.55, -0.3, 0.8]}
    - {name: red cup, category: container, on: table, position: [0.5, 0.05, 0.78]}
timeline:
  - {at: 0.5, command: "I am thirsty, pour me some orange juice"}
expect:
  end:
    - contains(red cup, orange juice)
    - on(orange juice, table)
    - hands empty
    - nothing on the floor
  run:
    order: [orange juice grasp orange juice, orange juice pour red cup, orange juice release orange juice]
    absent: [coke grasp coke]
time_limit: 90
