name: Three things onto one tray
description: >
  Ten objects, three of them named to the tray (the dataset's commands name
  one or two; the memory recalls the three parts).
  The tray fills from its far side, so that the hand never reaches over what
  stands on it already, and the pepper, set aside for the salt, goes down
  anywhere but behind the tray (an outside tester's table: filled from the
  middle, the repair for the third took the first two back off the tray).
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: tray, category: place, on: table, position: [0.55, 0.3, 0.75]}
    - {name: ketchup, category: squeezer, on: table, position: [0.5, -0.1, 0.8]}
    - {name: pepper, category: shaker, on: table, position: [0.45, -0.24, 0.78]}
    - {name: salt, category: shaker, on: table, position: [0.6, -0.3, 0.78]}
    - {name: soda, category: drink, on: table, position: [0.64, 0.0, 0.8]}
    - {name: bowl, category: bowl, on: table, position: [0.48, 0.02, 0.76]}
    - {name: cup, category: container, on: table, position: [0.62, -0.15, 0.78]}
    - {name: sugar, category: shaker, on: table, position: [0.45, -0.38, 0.78]}
    - {name: mayonnaise, category: squeezer, on: table, position: [0.62, -0.45, 0.8]}
    - {name: water, category: drink, on: table, position: [0.75, -0.3, 0.8]}
timeline:
  - {at: 0.5, command: "Put the ketchup, the pepper and the salt on the tray"}
expect:
  end:
    - on(ketchup, tray)
    - on(salt, tray)
    - on(pepper, tray)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
time_limit: 200
