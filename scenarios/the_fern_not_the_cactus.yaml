name: Water the fern, not the cactus
description: >
  Two pots and a sprinkler named outside the catalogue. "water the fern"
  names one of them: each pot is asked about under a pot's name with a
  first word of its own ("big pot", "small pot"), and the command with it,
  so the watering rule (the pots whose first word the command names) waters
  the fern alone.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: fern, category: pot, on: table, position: [0.58, 0.22, 0.78]}
    - {name: cactus, category: pot, on: table, position: [0.56, -0.25, 0.78]}
    - {name: watering can, category: sprinkler, on: table, position: [0.46, 0.0, 0.8]}
timeline:
  - {at: 0.5, command: could you water the fern}
expect:
  end:
    - watered(fern)
    - not watered(cactus)
    - on(watering can, table)
    - hands empty
    - nothing on the floor
  run:
    order: [watering can grasp watering can, watering can pour fern, watering can locate watering can]
time_limit: 120
