name: The pepper slips while it is set aside
description: >
  The three things onto one tray (tray_of_three.yaml), with the pepper,
  set aside for the salt, slipping from the hand as it is carried (a case
  of bench/disturb.py). The repairs that follow set the cup and the salt
  aside on a table with ten objects. The carry had taken the pepper over
  the table's far edge, where the hand could hover but not set it down;
  and the spots the arm failed at from each of nine other base poses were
  ruled out for all of them, until no free spot was left for the pepper
  and then for the cup: the robot gave up. A carry's check now sets the
  object down at its spot too, and a spot ruled out from another base pose
  stays ruled out for that pose only.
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
  - after: {started: pepper move table}
    delay: 0.675
    disturbance: {drop: pepper}
expect:
  end:
    - on(ketchup, tray)
    - on(salt, tray)
    - on(pepper, tray)
    - hands empty
    - nothing on the floor
  run:
    repaired: true
time_limit: 220
