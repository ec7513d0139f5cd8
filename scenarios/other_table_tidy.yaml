name: The soda is at the other table
description: Tidy to a place across tables; repair drives there and back.
world:
  tables: [kitchen table, side table]
  robot: {at: kitchen table}
  objects:
    - {name: tray, category: place, on: kitchen table, position: [0.55, 0.25, 0.75]}
    - {name: soda, category: drink, on: side table, position: [0.55, -0.1, 0.8]}
timeline:
  - {at: 0.5, command: Put the soda on the tray}
expect:
  end:
    - on(soda, tray)
    - robot at(kitchen table)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
    order: [side table go side table, soda grasp soda, kitchen table go kitchen table, soda locate tray,
            soda release soda]
time_limit: 120
