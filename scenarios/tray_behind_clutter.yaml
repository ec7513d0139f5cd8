name: A tray behind clutter
description: >
  The tray stands far back in the middle, shakers, a cup and a drink in
  front of it (an outside tester's table).  The cereal's first spot beside
  the chocolate milk on the tray is one the right arm cannot reach down to;
  the check rules it out and takes another point of the tray, where before
  the repair took the milk back off.
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: tray, category: place, on: table, position: [0.65, 0.0, 0.78]}
    - {name: pepper, category: shaker, on: table, position: [0.46, -0.1, 0.78]}
    - {name: sugar, category: shaker, on: table, position: [0.46, 0.02, 0.78]}
    - {name: red cup, category: container, on: table, position: [0.45, 0.14, 0.78]}
    - {name: coke, category: drink, on: table, position: [0.45, -0.22, 0.8]}
    - {name: chocolate milk, category: milk, on: table, position: [0.55, 0.33, 0.82]}
    - {name: frosted flakes cereal, category: cereal, on: table, position: [0.55, -0.36, 0.82]}
    - {name: mayonnaise, category: squeezer, on: table, position: [0.68, 0.32, 0.8]}
    - {name: bowl, category: bowl, on: table, position: [0.68, -0.33, 0.78]}
timeline:
  - {at: 0.5, command: Put the chocolate milk and the frosted flakes cereal on the tray}
expect:
  end:
    - on(chocolate milk, tray)
    - on(frosted flakes cereal, tray)
    - hands empty
    - nothing on the floor
  run:
    repaired: false
time_limit: 200
