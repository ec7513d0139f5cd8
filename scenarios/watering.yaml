name: Watering the yellow pot
description: >
  "please give the yellow pot some water": the sprinkler waters only the pot
  whose first word is the colour named, and is set back; the plan ends with
  the sprinkler located but still held, so the task's end releases it.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: green pot, category: pot, on: table, position: [0.62, 0.3, 0.78]}
    - {name: yellow pot, category: pot, on: table, position: [0.6, -0.05, 0.78]}
    - {name: big flowerpot, category: pot, on: table, position: [0.62, -0.38, 0.78]}
    - {name: red sprinkler, category: sprinkler, on: table, position: [0.45, 0.12, 0.8]}
timeline:
  - {at: 0.5, command: please give the yellow pot some water}
expect:
  end:
    - watered(yellow pot)
    - not watered(green pot)
    - not watered(big flowerpot)
    - on(red sprinkler, table)
    - hands empty
    - nothing on the floor
  run:
    order: [red sprinkler grasp red sprinkler, red sprinkler pour yellow pot, red sprinkler locate red sprinkler,
            red sprinkler release red sprinkler]
time_limit: 90
