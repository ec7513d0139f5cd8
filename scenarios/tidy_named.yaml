name: Putting the breakfast on the tray
description: Tidy to a place with both objects named; they go in list order.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: tray, category: place, on: table, position: [0.55, 0.3, 0.75]}
    - {name: chocolate milk, category: milk, on: table, position: [0.5, -0.3, 0.82]}
    - {name: corn flake cereal, category: cereal, on: table, position: [0.55, -0.05, 0.85]}
timeline:
  - {at: 0.5, command: Put the corn flake cereal and the chocolate milk on the tray}
expect:
  end:
    - on(corn flake cereal, tray)
    - on(chocolate milk, tray)
    - hands empty
    - nothing on the floor
  run:
    order: [chocolate milk locate tray, corn flake cereal locate tray]
time_limit: 120
