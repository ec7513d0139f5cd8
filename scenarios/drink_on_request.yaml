name: Bring me a cup of apple juice
description: Drink on request from a command; the cup first goes in front of the user.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: green cup, category: container, on: table, position: [0.6, 0.35, 0.78]}
    - {name: apple juice, category: drink, on: table, position: [0.55, -0.3, 0.8]}
    - {name: water, category: drink, on: table, position: [0.62, -0.05, 0.8]}
timeline:
  - {at: 0.5, command: Bring me a cup of apple juice}
expect:
  end:
    - contains(green cup, apple juice)
    - hands empty
    - nothing on the floor
  run:
    order: [green cup locate table, apple juice pour green cup, apple juice release apple juice]
    absent: [water grasp water]
time_limit: 120
