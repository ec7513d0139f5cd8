name: Both hands full
description: >
  The robot starts with a cup in each hand and is asked for ketchup: the
  grasp has no free hand, so repair sets one cup down first.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: red cup, category: container, hand: left}
    - {name: blue cup, category: container, hand: right}
    - {name: ketchup, category: squeezer, on: table, position: [0.5, -0.2, 0.8]}
    - {name: white plate, category: plate, on: table, position: [0.5, 0.3, 0.75]}
timeline:
  - {at: 0.5, command: some ketchup please}
expect:
  end:
    - hands empty
    - nothing on the floor
    - every object on a surface
  run:
    repaired: true
    order: [ketchup grasp ketchup, ketchup release ketchup]
time_limit: 120
