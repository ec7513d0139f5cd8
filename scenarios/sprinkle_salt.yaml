name: Salt in the cup
description: A shaker is sprinkled, not poured, over the first container.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: salt, category: shaker, on: table, position: [0.5, -0.3, 0.78]}
    - {name: sugar, category: shaker, on: table, position: [0.5, 0.35, 0.78]}
    - {name: blue cup, category: container, on: table, position: [0.5, 0.02, 0.78]}
timeline:
  - {at: 0.5, command: can I have some salt}
expect:
  end:
    - contains(blue cup, salt)
    - hands empty
    - nothing on the floor
  run:
    order: [salt grasp salt, salt sprinkle blue cup, salt locate salt, salt release salt]
time_limit: 90
